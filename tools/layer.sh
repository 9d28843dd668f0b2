# Layer sizing of the transient job lists (sourced by tools/fig3a_jobs.sh and tools/fig3c_jobs.sh):
#   layer_n H       mobile particles, N = 400 H / 30 (l_x ~ 20 a), at least 150
#   layer_phi H P   fill fraction of a layer prepared at P_hat = P (J_i = 1e-3): 0.80 below
#                   H = 30 a (thin layers do not always pack at 0.81); 0.81 up to H = 300 a (these
#                   compact to the steady phi_bulk, 0.817-0.821, within the preparation's 3
#                   strains: measured at H = 50-200 a); from H = 300 a the measured steady phi_bulk,
#                   0.818 at P_hat = 0.2 and 0.816 at P_hat = 0.75 (filled at 0.81, an H = 400 a
#                   layer still compacts after 3 strains: docs/physics.md §8). Above H = 400 a
#                   the preparation cannot relax the fill ("How long a thick layer takes to
#                   relax"); at H = 1600 a five fills of seed 1 put the steady one at 0.8186 +-
#                   0.0002, with a spread of 0.14 P_ext in P_b between packings: 0.818 lies 0.0006
#                   under it, -3.9 % in the model's P_b(0+), and every layer keeps 0.818
#                   (docs/physics.md §8 "The steady fill at H/a = 1600"); above H = 800 a the
#                   step re-prepares without friction (layer_step_prep_mu)
#   layer_kn H [F]  normal spring of a preparation, kn = 400 max(1, F (H / 100)^2) (F defaults
#                   to 1); kt = kn / 4 is layer_kt KN. The preparation's pressure is P_ext, so
#                   these springs leave overlaps far below 1e-3 a there
#   layer_kn_prep H NAME
#                   normal spring of a Fig 3a preparation run (NAME s1, s2, ..., mu0): layer_kn H,
#                   except for the frictional seeds above H = 800 a: kn = 400. Their runs end
#                   the step on their own springs at strain 1e-3 (layer_prep_end), so the springs
#                   serve the preparation alone, at P_ext, where kn = 400 leaves overlaps of at
#                   most 5-7e-4 a (H = 400 a); the block-Jacobi CG then needs 167 iterations a
#                   solve where kn = 102400 needs 1056 (the H = 1600 a preparation's state at
#                   strain 0.09).
#                   At H = 400 a, three seeds each, kn = 400 against layer_kn's 6400: phi_bulk
#                   0.8202 against 0.8198, P_b(0+) of the steps 1009 +- 56 against 1008 +- 47,
#                   281 s of preparation against 1280 (docs/physics.md §8 "Soft springs for the
#                   preparation alone"). At H = 1600 a seed 1 took 1423 s to its 3-strain cap and
#                   ended unsteady (P_b/P_ext 0.80): not the springs but the fill, which a layer
#                   that thick cannot relax, and the scatter of the steady test's P_b window
#                   (docs/physics.md §8 "How long a thick layer takes to relax"). The mu0 run
#                   keeps layer_kn H: its step to 0.6 on those springs is the point
#   cal_kn H        the gamma0 runs' preparation springs (tools/cal_jobs.sh, P_hat = 0.75),
#                   kn = 400 max(1, (H / 60)^2)
#   layer_kn_step H [F]
#                   normal spring of the step to J_f, kn = 25600 max(1/4, F (H / 100)^2): the
#                   pressure after the step grows ~ H^2 (~ J_f for F = 4 J_f / 0.1 at P_hat = 0.75),
#                   and P_b(0+) converges in kn only once the overlaps at its peak are ~ 0.2 % of a
#                   (the stiffness ladder of tools/kn_jobs.sh, docs/physics.md §8: with the
#                   preparation's springs the step's P_b(0+) came out up to 2.45 times too low)
#   layer_kn_step_jf H JF
#                   layer_kn_step H (4 JF / 0.1): the step to J_f = JF at P_hat = 0.75 (Fig 3c,
#                   the gamma0 runs)
#   layer_disp_step KN [JF]
#                   the largest displacement per step of a step to J_f = JF on springs KN:
#                   nothing (the config's disp_max, 2e-3 a) or "--set disp_max=D ". Two rules:
#                   - JF >= 0.01, or no JF (Fig 3a, Fig 2, the gamma0 runs, the stiffness
#                     ladder: J_f = 0.03 ... 1), the high-pressure rule: 2e-3 up to KN = 102400,
#                     D = 2e-3 102400 / KN above. Once P has relaxed after the peak, the overlaps
#                     on stiff springs are far below disp_max, contacts open and close within a
#                     step, and the dilation comes out dt-dependent: at H = 60 a, KN = 409600
#                     the dilation at strain 0.3 is 0.030 / 0.042 / 0.044 with disp_max 2e-3 /
#                     1e-3 / 5e-4, against 0.044 at KN = 102400 (docs/physics.md §8). The rule
#                     keeps disp_max / overlap at most that of KN = 102400 at 2e-3, where halving
#                     disp_max changed it by 3 %. The P_b(0+) peak needs it too: at H = 800 a
#                     (KN = 1638400) 2e-3 lost the peak (P_b fell to ~30 P_rep after the step),
#                     and on 5e-4 P_b was 17 % above 1.25e-4's at strain 0.024.
#                   - JF < 0.01, the transition rule: D = 2e-3 25600 / KN (a quarter of the
#                     first rule's), at most 2e-3. These steps end near the frictional
#                     transition, at a few to a few hundred P_rep, where the first rule is too
#                     coarse on stiff springs: a steady run on KN = 163840 at P_hat = 10,
#                     J = 1e-3 is 0.020 denser on 1.25e-3 than on 3.125e-4, which agrees with
#                     1.5625e-4 and with SM1's springs; the H/a = 400 step to J_f = 0.005
#                     (KN = 81920) flows at 6.1 P_rep on 2e-3 and jams (P_b(0+) 139) on 5e-4.
#                     At J_f = 0.01 the first rule is converged (P_b(0+) 313 on 1.25e-3, 315 on
#                     6.25e-4). (docs/physics.md §9 "The transition on the steps' springs, and
#                     their time step", "A time step for the transition".)
#   layer_step_end H
#                   strain_end of a Fig 3a step: 0.6 up to H = 400 a (the paper's sizes: the peak
#                   and the decay after it), 0.04 above (the peak only, at strain 0.013-0.018 from
#                   H = 200 a; a unit of strain costs ~ H^2 at fixed disp_max)
#   layer_step_end_jf H JF
#                   strain_end of a Fig 3c step to J_f = JF: 0.6 up to H = 100 a; above it the
#                   peak only, 0.06 from J_f = 0.03 and 0.2 below. At H = 100 a the peak is at
#                   strain 0.03-0.04 from J_f = 0.03 and 0.07-0.08 at J_f = 0.005-0.01 (earlier in
#                   thicker layers: Fig 3a's moves from 0.024 to 0.013-0.018 from H = 100 a to
#                   400 a), and a unit of strain costs more at larger J_f (disp_max ~ 1 / kn ~
#                   1 / J_f): at H = 400 a the step to J_f = 1 took 3525 s to strain 0.06, beside
#                   two other runs on the 2-core machine (2026-12-22)
#   layer_mu0_step H
#                   1 when the Fig 3a frictionless comparison (mu_p = 0) gets its own step on the
#                   step springs, 0 above H = 800 a: there the step of its preparation run (to
#                   strain 0.6 on kn = layer_kn H) is the point. The step springs are sized for the
#                   frictional peak, ~ H^2; without friction P_b stays at 14-25 P_rep from
#                   H = 100 a to 800 a, while kn = 400 (H / 100)^2 stiffens ~ H^2: its largest
#                   overlap at H = 400 a (kn = 6400, 2.1e-3 a, median over the step) scaled by
#                   1 / kn is ~ 1.3e-4 a at 1600 a, that of the H = 200 a step on the step springs
#                   (1.4e-4 a at the peak; report "Contact stiffness"). At H = 400 a the two
#                   springs agree within 5 % (23.5 against 22.3 P_rep, 2026-12-24); H = 800 a is
#                   run both ways too. The step springs took 314 s to strain 0.6 at H = 400 a and
#                   1934 s at 800 a; the same factor again is about 12 000 s at 1600 a
#                   (docs/physics.md §8 "The frictionless comparison at H/a = 1600").
#                   tools/report.py (MU0_STEP_HMAX in tools/h5schema.py) reads those runs from
#                   fig3a_prep
#   layer_prep_end H NAME
#                   strain_end of a Fig 3a preparation run (NAME s1, s2, ..., mu0): its step on the
#                   preparation's springs runs to 0.6 (the soft reference of report "Contact
#                   stiffness"; for mu0 above H = 800 a the point itself, layer_mu0_step), except
#                   for the frictional seeds above H = 800 a: 1e-3, the step phase's first frame
#                   (the prepared packing) and no more. On the soft springs that step costs more
#                   than the preparation: the H = 1600 a seed 1 of 2026-12-17 spent 15 319 s in
#                   all on 0.67 strain of preparation and the 0.6 of its step; at about 6400 s a
#                   strain of preparation (docs/campaign.md, 2026-12-17) that leaves about 11 000 s
#                   to the step
#   layer_step_prep_mu H
#                   "--set prep_mu_p=0 " above H = 800 a, else nothing: there the Fig 3a step's
#                   0.02 re-preparation on the step springs slides without friction. The soft
#                   preparation's overlaps start it on springs 16 384 times stiffer, at contact
#                   forces far above f_rep (99.9 % of the contacts frictional), an artefact of the
#                   springs' change at a P_hat meant frictionless. With friction, seed 1 (phi_bulk
#                   0.8180) got out of it by strain 0.01; seed 2 (0.8189) and the 0.8195 fill
#                   locked (dt 4.9e-5 and 4.6e-6 t0, strain 4e-5 after 1800 and 1329 s of run);
#                   without it the 0.8195 fill's ended in 1750 s, 0 % frictional (docs/physics.md
#                   §8 "A preparation without friction"). Up to H = 800 a they keep friction, as
#                   they always ran: those of H <= 200 a start 6-76 % frictional and end 0-5 %
#                   frictional, and none of them locked
#   layer_reprep H  strain of a Fig 3a step's re-preparation at J_i on the step springs, before the
#                   step: 0.2 up to H = 400 a, 0.02 above. The change of springs starts it at 10-81
#                   P_ext (the softer springs' overlaps), and after 0.02 strain it is still at
#                   1.18-1.75 P_ext at H = 100-200 a; a step started there carries part of it into
#                   its peak (within an H, ln P_b(0+) on the ln of the start: slope 0.62 over H =
#                   50-200 a after 0.02, 0.17 after 0.2). After 0.2 P_b(0+) is 10 % lower at H = 50
#                   a and at 100 a 20 % on three seeds, 9 +- 5 % on nine (a tenth, the size of a
#                   three-seed mean's error), and unchanged at 200 a (-3 %) and 400 a (994 +- 101
#                   against 1008 +- 47 after 0.02, same packings). Above H = 400 a a strain on the
#                   step springs costs 16 times one at 400 a (N H / disp_max), and 0.2 of it five
#                   times the 0.04-strain step: those keep 0.02. The Fig 3c and gamma0 steps keep
#                   0.02 too (tools/fig3c_jobs.sh, tools/cal_jobs.sh; docs/physics.md §8 "The
#                   re-preparation's end" and "The re-preparation's length")
layer_n() { awk -v h="$1" 'BEGIN { n = int(400 * h / 30); if (n < 150) n = 150; print n }'; }
layer_phi() {
  awk -v h="$1" -v p="$2" 'BEGIN { print (h < 30) ? 0.80 : (h < 300) ? 0.81 : (p < 0.5) ? 0.818 : 0.816 }'
}
layer_kn() {
  awk -v h="$1" -v f="${2:-1}" 'BEGIN { k = 400 * f * (h / 100) ^ 2; if (k < 400) k = 400; printf "%.6g", k }'
}
layer_kn_prep() { # soft where the run's own step is its first frame only (layer_prep_end)
  if [ "$(layer_prep_end "$1" "$2")" = 0.001 ]; then echo 400; else layer_kn "$1"; fi
}
layer_kt() { awk -v k="$1" 'BEGIN { printf "%.6g", k / 4 }'; }
layer_kn_step() {
  awk -v h="$1" -v f="${2:-1}" 'BEGIN { k = 25600 * f * (h / 100) ^ 2; if (k < 6400) k = 6400; printf "%.6g", k }'
}
layer_kn_step_jf() { layer_kn_step "$1" "$(awk -v j="$2" 'BEGIN { print 4 * j / 0.1 }')"; }
layer_disp_step() {
  awk -v k="$1" -v j="${2:-}" 'BEGIN {
    if (j != "" && j + 0 < 0.01) { if (k > 25600) printf "--set disp_max=%.4g ", 2e-3 * 25600 / k }
    else if (k > 102400) printf "--set disp_max=%.3g ", 2e-3 * 102400 / k }'
}
layer_step_prep_mu() { awk -v h="$1" 'BEGIN { if (h > 800) printf "--set prep_mu_p=0 " }'; }
layer_reprep() { awk -v h="$1" 'BEGIN { print (h > 400) ? 0.02 : 0.2 }'; }
layer_step_end() { awk -v h="$1" 'BEGIN { print (h > 400) ? 0.04 : 0.6 }'; }
layer_step_end_jf() {
  awk -v h="$1" -v j="$2" 'BEGIN { print (h <= 100) ? 0.6 : (j >= 0.03) ? 0.06 : 0.2 }'
}
cal_kn() { awk -v h="$1" 'BEGIN { k = 400 * (h / 60) ^ 2; if (k < 400) k = 400; printf "%.6g", k }'; }
layer_mu0_step() { awk -v h="$1" 'BEGIN { print (h <= 800) ? 1 : 0 }'; }
layer_prep_end() {
  awk -v h="$1" -v c="$2" 'BEGIN { print (h > 800 && c != "mu0") ? 0.001 : 0.6 }'
}

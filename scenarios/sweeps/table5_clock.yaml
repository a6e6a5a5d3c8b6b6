# Seed 000, Table 5: baseline and successive USO clock-model variations on the Phase 2b 30-km MMS1 case.
# Each case picks its Table 5 row through uso_clock.case (nodes/roles/truth_world/uso_clock.py TABLE5_CASES).
# The seed "modified [GEONS's clock PNVRs] as necessary to ensure proper tuning"; here the filter's
# process-noise rates follow the truth's noise levels in the noise cases (q1 = h0/2, q2 = 2 pi^2 h-2;
# q3 = the truth's q3 plus the 1e-34 the filter's default adds for the unmodelled umbra and aging terms,
# nodes/roles/geons/config.py), which is our reading of "proper tuning"; the aging (b1) and umbra (b3) cases
# keep the baseline tuning. The umbra events are the seed's per-orbit worst case (uso_clock.umbra_events
# default). Verdicts from the base scenario's analysis.settle_s. Results: Figures 12-14 (maximum clock
# bias, RSS position and velocity error).
name: table5_clock
base: ../phase2b_30km_mms1.yaml
seed: 1
spacecraft: mms1
cases:
  - name: baseline
    set: {uso_clock.case: baseline}
  - name: "h0*100"
    set: {uso_clock.case: "h0*100", geons.clock_q1_s2_per_s: 1.2e-20}
  - name: "h-2*100"
    set: {uso_clock.case: "h-2*100", geons.clock_q2_s2_per_s3: 1.58e-24}
  - name: "q3*100"
    set: {uso_clock.case: "q3*100", geons.clock_q3_s2_per_s5: 1.01e-34}
  - name: "b1*2"
    set: {uso_clock.case: "b1*2"}
  - name: "b3*2"
    set: {uso_clock.case: "b3*2"}
  - name: all
    set:
      uso_clock.case: all
      geons.clock_q1_s2_per_s: 1.2e-20
      geons.clock_q2_s2_per_s3: 1.58e-24
      geons.clock_q3_s2_per_s5: 1.01e-34

# What a mission team asks next (issue 12, item 5), on the converged Phase 2b 30-km MMS1 baseline:
# the receiver's tracking schedule and its acquisition sensitivity. Every case sets the three receiver
# fields it varies explicitly (nodes/roles/navigator/receiver.py ReceiverConfig), so the result does not
# depend on the base scenario's receiver section. The filter's tuning is the baseline's in every case.
# - power_limit_re: the receiver is powered only below this radius (Earth radii); null = always on, as
#   MMS later flew (Phase 2b's 15 Re is seed 000 Table 2's schedule);
# - acquisition/tracking thresholds: seed Table 2's 28 dB-Hz, and ~25 dB-Hz, the sensitivity the
#   Navigator flight receiver was reported to acquire down to (tracking held to the same level).
name: whatif_receiver
base: ../phase2b_30km_mms1.yaml
seed: 1
spacecraft: mms1
cases:
  - name: baseline
    set:
      receiver: {power_limit_re: 15.0, acquisition_threshold_dbhz: 28.0, tracking_threshold_dbhz: 28.0}
  - name: always_on
    set:
      receiver: {power_limit_re: null, acquisition_threshold_dbhz: 28.0, tracking_threshold_dbhz: 28.0}
  - name: acquire_25dbhz
    set:
      receiver: {power_limit_re: 15.0, acquisition_threshold_dbhz: 25.0, tracking_threshold_dbhz: 25.0}
  - name: always_on_25dbhz
    set:
      receiver: {power_limit_re: null, acquisition_threshold_dbhz: 25.0, tracking_threshold_dbhz: 25.0}
  - name: off_above_10re
    set:
      receiver: {power_limit_re: 10.0, acquisition_threshold_dbhz: 28.0, tracking_threshold_dbhz: 28.0}
  - name: off_above_20re
    set:
      receiver: {power_limit_re: 20.0, acquisition_threshold_dbhz: 28.0, tracking_threshold_dbhz: 28.0}

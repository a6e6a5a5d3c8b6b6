# Seed 001, final (5th) perigee-raise maneuver: the scenarios of Table 3, 42/37/24-h arcs, 5/24/48-h
# predictions. Scenarios 5, 6 and 8 are the "intense" 24-h schedules with two more DSN passes.
name: final_perigee_raise
description: >
  MMS commissioning, final perigee raise in the Phase 1a orbit (1.2 x 12 Re). Arcs end at the planning
  time, 5 h before the execution at apogee; 24-h and 48-h predictions for acquisition data.
epoch_utc: "2014-10-25T12:00:00"   # assumption: a perigee passage ~10 days after separation
orbit:
  elements: mean                    # the Phase 1a orbit by its size (1.2 x 12 Re)
  perigee_altitude_km: 1275.6       # 1.2 Re
  apogee_radius_re: 12.0
  inclination_deg: 28.5
  raan_deg: 21.0
  arg_perigee_deg: 0.0
  true_anomaly_deg: 0.0
spacecraft: [mms1, mms2, mms3, mms4]
maneuver: {apogee: 3, delta_v_mps: 2.5, thrust_n: 18.0}
planning_lead_h: 5
predictions_h: [5, 24, 48]
relative_horizon_h: 120      # the 5-day relative-position requirement (through the unmodelled-error burn)
tracking:
  dsn_contacts_per_rev: [6, 3]   # six in the first post-burn orbit, three in the next
  contact_min: 20
  handover_min: 10
  budget_h_per_6h: 2.5
cases:
  - {name: S1-42h, label: "1: DSN R+D, drag", arc_h: 42, sn: false, solve_for: [USERDRAG]}
  - {name: S1-37h, label: "1: DSN R+D, drag", arc_h: 37, sn: false, solve_for: [USERDRAG]}
  - {name: S1-24h, label: "1: DSN R+D, drag", arc_h: 24, sn: false, solve_for: [USERDRAG]}
  - {name: S2-42h, label: "2: DSN R+D", arc_h: 42, sn: false}
  - {name: S2-37h, label: "2: DSN R+D", arc_h: 37, sn: false}
  - {name: S2-24h, label: "2: DSN R+D", arc_h: 24, sn: false}
  - {name: S3-42h, label: "3: DSN R+D, SRP", arc_h: 42, sn: false, solve_for: [SOLRAD]}
  - {name: S3-37h, label: "3: DSN R+D, SRP", arc_h: 37, sn: false, solve_for: [SOLRAD]}
  - {name: S3-24h, label: "3: DSN R+D, SRP", arc_h: 24, sn: false, solve_for: [SOLRAD]}
  - {name: S4-42h, label: "4: DSN+SN R+D", arc_h: 42}
  - {name: S4-37h, label: "4: DSN+SN R+D", arc_h: 37}
  - {name: S4-24h, label: "4: DSN+SN R+D", arc_h: 24}
  - name: S5-24h
    label: "5: DSN+SN R+D, intense"
    arc_h: 24
    extra_contacts: [{tracker: MAD8, after_h: 0}, {tracker: DS46, after_h: 8}]
  - name: S6-24h
    label: "6: DSN-only R+D, intense"
    arc_h: 24
    sn: false
    extra_contacts: [{tracker: MAD8, after_h: 0}, {tracker: DS46, after_h: 8}]
  - {name: S7-42h, label: "7: DSN D + SN R+D", arc_h: 42, dsn_types: [rate]}
  - {name: S7-37h, label: "7: DSN D + SN R+D", arc_h: 37, dsn_types: [rate]}
  - {name: S7-24h, label: "7: DSN D + SN R+D", arc_h: 24, dsn_types: [rate]}
  - name: S8-24h
    label: "8: DSN D + SN R+D, intense"
    arc_h: 24
    dsn_types: [rate]
    extra_contacts: [{tracker: MAD8, after_h: 0}, {tracker: DS46, after_h: 8}]
  # Sensitivity to the assumptions behind the seed comparison (see the notes below): "sparse", the
  # 2.5 h per 6 h budget halved (about half the SN contacts our rules find; the seed's Figure 14
  # schedule is not in its text); "eph3", "iono5": TDRS ephemeris and ionosphere errors three and
  # five times Table A-2's.
  - {name: S4-24h-sparse, label: "4, tracking budget 1.25 h / 6 h", arc_h: 24, tracking: {budget_h_per_6h: 1.25}}
  - {name: S4-37h-sparse, label: "4, tracking budget 1.25 h / 6 h", arc_h: 37, tracking: {budget_h_per_6h: 1.25}}
  - {name: S7-24h-sparse, label: "7, tracking budget 1.25 h / 6 h", arc_h: 24, dsn_types: [rate], tracking: {budget_h_per_6h: 1.25}}
  - {name: S7-37h-sparse, label: "7, tracking budget 1.25 h / 6 h", arc_h: 37, dsn_types: [rate], tracking: {budget_h_per_6h: 1.25}}
  - name: S5-24h-sparse
    label: "5, tracking budget 1.25 h / 6 h"
    arc_h: 24
    extra_contacts: [{tracker: MAD8, after_h: 0}, {tracker: DS46, after_h: 8}]
    tracking: {budget_h_per_6h: 1.25}
  - name: S8-24h-sparse
    label: "8, tracking budget 1.25 h / 6 h"
    arc_h: 24
    dsn_types: [rate]
    extra_contacts: [{tracker: MAD8, after_h: 0}, {tracker: DS46, after_h: 8}]
    tracking: {budget_h_per_6h: 1.25}
  - {name: S4-24h-eph3, label: "4, EPHERTDR x3", arc_h: 24, consider: {EPHERTDR: 3}}
  - {name: S4-37h-eph3, label: "4, EPHERTDR x3", arc_h: 37, consider: {EPHERTDR: 3}}
  - {name: S7-37h-eph3, label: "7, EPHERTDR x3", arc_h: 37, dsn_types: [rate], consider: {EPHERTDR: 3}}
  - {name: S4-24h-iono5, label: "4, IONO x5", arc_h: 24, consider: {IONO: 5}}
# The orbit's orientation and the epoch are assumptions: the same cases with the apogee 90 deg further
# east, the perigee 90 deg further along the orbit, and the epoch 6 h later.
variants:
  - {name: raan+90, label: "RAAN 111 deg", set: {orbit.raan_deg: 111.0}, cases: [S4-24h, S4-37h, S5-24h, S7-24h, S7-37h, S8-24h]}
  - {name: argp+90, label: "arg. of perigee 90 deg", set: {orbit.arg_perigee_deg: 90.0}, cases: [S4-24h, S4-37h, S5-24h, S7-24h, S7-37h, S8-24h]}
  - {name: epoch+6h, label: "epoch 6 h later", set: {epoch_utc: "2014-10-25T18:00:00"}, cases: [S4-24h, S4-37h, S5-24h, S7-24h, S7-37h, S8-24h]}
# Seed Table 5 (mm/s) for the side-by-side columns; acquisition as the seed's bound (m).
# Each note says which contributor makes a gap beyond a factor 2 and which case or variant shows it.
seed_comparison:
  S4-24h:
    maneuver_planning_mmps: 4.0
    thruster_calibration_mmps: 3.69
    acquisition_bound_m: 250
    note: >
      Schedule. Our largest terms are the range biases (MEASBI) and the TDRS ephemeris (EPHERTDR),
      the seed's major sources too, but our rules fill the 2.5 h / 6 h budget with SN contacts (the
      seed's Figure 14 schedule is not in its text); with half the budget (S4-24h-sparse) both the
      planning and the thruster-calibration figures come within a factor 2 of the seed's. A TDRS
      ephemeris error three times Table A-2's (S4-24h-eph3) does the same; the ionosphere
      (S4-24h-iono5) and the orbit orientation and epoch (variants) move them by less than 1.4.
  S4-37h: {maneuver_planning_mmps: 1.9, thruster_calibration_mmps: 2.59, acquisition_bound_m: 150}
  S5-24h: {maneuver_planning_mmps: 2.3, thruster_calibration_mmps: 3.20, acquisition_bound_m: 250}
  S7-24h: {maneuver_planning_mmps: 2.0, thruster_calibration_mmps: 2.93, acquisition_bound_m: 250}
  S7-37h: {maneuver_planning_mmps: 1.9, thruster_calibration_mmps: 2.57, acquisition_bound_m: 250}
  S8-24h:
    maneuver_planning_mmps: 1.8
    thruster_calibration_mmps: 3.41
    acquisition_bound_m: 250
    note: >
      Within a factor 2, but note the pattern of every final-raise case: the seed's value at the
      definitive apogee (5.6 h after the start of the 24-h arc) is up to twice its own planning figure,
      ours about equal to ours, both set by EPHERTDR and MEASBI; the sparser schedule
      (S8-24h-sparse) and the TDRS ephemeris error (S7-37h-eph3) raise it most.

# Seed 001, first perigee-raise maneuver: the scenarios of Table 1 (one-way 1-5, two-way 7-9), 24-h and
# 37-h arcs.
name: first_perigee_raise
description: >
  MMS commissioning, first perigee raise. Separation at first perigee of the 185 km x 12 Re injection
  orbit (1-day period), planning 79 h later, 5-h prediction to the execution at the 4th apogee.
epoch_utc: "2014-10-15T12:00:00"   # separation at first perigee (seed 001)
orbit:
  elements: mean           # the seed gives the orbit by its size and its 1-day period
  perigee_altitude_km: 185
  period_h: 24.0            # "185 km x 12 Re with a 1 day period": apogee radius 12.2 Re
  inclination_deg: 28.5
  raan_deg: 21.0            # assumption: apogee towards the Sun (RA ~201 deg on 15 Oct)
  arg_perigee_deg: 0.0      # assumption
  true_anomaly_deg: 0.0     # at perigee
spacecraft: [mms1, mms2, mms3, mms4]
maneuver: {apogee: 4, delta_v_mps: 2.5, thrust_n: 18.0}   # 84 h after separation
planning_lead_h: 5
predictions_h: [5]
tracking:
  dsn_contacts_per_rev: [3]
  contact_min: 20
  handover_min: 10
  budget_h_per_6h: 2.5
cases:
  # one-way Doppler on the spacecraft USO (Table 1 scenarios 1-5; scenarios 1 and 2 differ only by a
  # minor schedule change and are one case here); noise/weights as two-way Doppler (assumption)
  - {name: S1-24h, label: "1,2: DSN 1-way D, drag", arc_h: 24, sn: false, dsn_types: [rate1], solve_for: [USERDRAG]}
  - {name: S1-37h, label: "1,2: DSN 1-way D, drag", arc_h: 37, sn: false, dsn_types: [rate1], solve_for: [USERDRAG]}
  - {name: S3-24h, label: "3: DSN+SN 1-way D, drag", arc_h: 24, dsn_types: [rate1], sn_types: [rate1], solve_for: [USERDRAG]}
  - {name: S3-37h, label: "3: DSN+SN 1-way D, drag", arc_h: 37, dsn_types: [rate1], sn_types: [rate1], solve_for: [USERDRAG]}
  - name: S4-24h
    label: "4: DSN+SN 1-way D, drag, clock drift"
    arc_h: 24
    dsn_types: [rate1]
    sn_types: [rate1]
    solve_for: [USERDRAG, CLKDRIFT]
  - name: S4-37h
    label: "4: DSN+SN 1-way D, drag, clock drift"
    arc_h: 37
    dsn_types: [rate1]
    sn_types: [rate1]
    solve_for: [USERDRAG, CLKDRIFT]
  - name: S5-24h
    label: "5: DSN+SN 1-way D, drag, clock drift + accel"
    arc_h: 24
    dsn_types: [rate1]
    sn_types: [rate1]
    solve_for: [USERDRAG, CLKDRIFT, CLKACCEL]
  - name: S5-37h
    label: "5: DSN+SN 1-way D, drag, clock drift + accel"
    arc_h: 37
    dsn_types: [rate1]
    sn_types: [rate1]
    solve_for: [USERDRAG, CLKDRIFT, CLKACCEL]
  # two-way (the seed's focus)
  - {name: S7-24h, label: "7: DSN 2-way R+D, drag", arc_h: 24, sn: false, solve_for: [USERDRAG]}
  - {name: S7-37h, label: "7: DSN 2-way R+D, drag", arc_h: 37, sn: false, solve_for: [USERDRAG]}
  - {name: S8-24h, label: "8: DSN+SN 2-way R+D, drag", arc_h: 24, solve_for: [USERDRAG]}
  - {name: S8-37h, label: "8: DSN+SN 2-way R+D, drag", arc_h: 37, solve_for: [USERDRAG]}
  - {name: S9-24h, label: "9: DSN D + SN R+D, drag", arc_h: 24, dsn_types: [rate], solve_for: [USERDRAG]}
  - {name: S9-37h, label: "9: DSN D + SN R+D, drag", arc_h: 37, dsn_types: [rate], solve_for: [USERDRAG]}
  # Sensitivity to the assumptions behind the seed comparison (see the notes below). "sparse": the
  # 2.5 h per 6 h thermal/power budget halved, i.e. about half the SN contacts our scheduling rules
  # find (the seed's Figure 4 schedule is not in its text); "eph3", "iono5": TDRS ephemeris and
  # ionosphere errors three and five times Table A-2's (our iono model is illustrative);
  # "formal": the noise taken equal to the Table A-3 weights (the formal covariance);
  # "pot10": the gravity-field error ten times 300 % of JGM-3 - JGM-2.
  - {name: S8-24h-sparse, label: "8, tracking budget 1.25 h / 6 h", arc_h: 24, solve_for: [USERDRAG], tracking: {budget_h_per_6h: 1.25}}
  - {name: S8-37h-sparse, label: "8, tracking budget 1.25 h / 6 h", arc_h: 37, solve_for: [USERDRAG], tracking: {budget_h_per_6h: 1.25}}
  - {name: S9-24h-sparse, label: "9, tracking budget 1.25 h / 6 h", arc_h: 24, dsn_types: [rate], solve_for: [USERDRAG], tracking: {budget_h_per_6h: 1.25}}
  - {name: S9-37h-sparse, label: "9, tracking budget 1.25 h / 6 h", arc_h: 37, dsn_types: [rate], solve_for: [USERDRAG], tracking: {budget_h_per_6h: 1.25}}
  - {name: S8-24h-eph3, label: "8, EPHERTDR x3", arc_h: 24, solve_for: [USERDRAG], consider: {EPHERTDR: 3}}
  - {name: S8-37h-eph3, label: "8, EPHERTDR x3", arc_h: 37, solve_for: [USERDRAG], consider: {EPHERTDR: 3}}
  - {name: S9-37h-eph3, label: "9, EPHERTDR x3", arc_h: 37, dsn_types: [rate], solve_for: [USERDRAG], consider: {EPHERTDR: 3}}
  - {name: S8-24h-iono5, label: "8, IONO x5", arc_h: 24, solve_for: [USERDRAG], consider: {IONO: 5}}
  - {name: S8-37h-iono5, label: "8, IONO x5", arc_h: 37, solve_for: [USERDRAG], consider: {IONO: 5}}
  - name: S8-24h-formal
    label: "8, noise = Table A-3 weights"
    arc_h: 24
    solve_for: [USERDRAG]
    noise: {dsn: {range_m: 20.0, rate_mps: 0.1}, sn: {range_m: 30.0, rate_mps: 0.131}}
  - {name: S8-24h-pot10, label: "8, POTERROR x10", arc_h: 24, solve_for: [USERDRAG], consider: {POTERROR: 10}}
# The orbit's orientation and timing are assumptions: the same cases with the apogee 90 deg further
# east, the perigee 90 deg further along the orbit, and the epoch (separation) 6 h later.
variants:
  - {name: raan+90, label: "RAAN 111 deg", set: {orbit.raan_deg: 111.0}, cases: [S8-24h, S8-37h, S9-24h, S9-37h]}
  - {name: argp+90, label: "arg. of perigee 90 deg", set: {orbit.arg_perigee_deg: 90.0}, cases: [S8-24h, S8-37h, S9-24h, S9-37h]}
  - {name: epoch+6h, label: "separation 6 h later", set: {epoch_utc: "2014-10-15T18:00:00"}, cases: [S8-24h, S8-37h, S9-24h, S9-37h]}
# Seed figures for the report's comparison (Table 4: mm/s; Table 2: m and mm/s). Each note says which
# contributor makes a gap beyond a factor 2 and which case or variant shows it.
seed_comparison:
  S8-24h:
    maneuver_planning_mmps: 27.3
    thruster_calibration_mmps: 9.2
    relative_pos_m: 646.16
    relative_vel_mmps: 23.867
    note: >
      Schedule. Our largest terms are the TDRS ephemeris (EPHERTDR) and the range biases (MEASBI),
      the seed's major sources too, but our rules fill the 2.5 h / 6 h budget with SN contacts (the
      seed's Figure 4 schedule is not in its text). The 24-h arc holds one perigee pass, 7 h before
      the planning time: with half the budget (S8-24h-sparse) the tracking after it shrinks, C_D and
      the post-perigee orbit separate poorly through the DSN range biases, the planning error grows
      about fourfold and the relative errors come within a factor 2 of the seed's. The
      thruster-calibration figure, set by EPHERTDR, roughly doubles with the TDRS ephemeris error
      three times Table A-2's (S8-24h-eph3) or with the sparser schedule, and stays below half the
      seed's with either alone. The gravity-field error (S8-24h-pot10, ten times ours), the ionosphere (S8-24h-iono5), reading
      the Table A-3 weights as the noise (S8-24h-formal) and the orbit orientation and epoch
      (variants) do not explain it.
  S8-37h:
    maneuver_planning_mmps: 4.5
    thruster_calibration_mmps: 4.2
    relative_pos_m: 158.59
    relative_vel_mmps: 5.867
    note: >
      TDRS ephemeris. Over 37 h the schedule matters less (S8-37h-sparse); EPHERTDR is the largest
      term, and three times Table A-2's (S8-37h-eph3) gives the seed's planning figure and relative
      velocity and brings the thruster calibration within a factor 2. Our EPHERTDR is a constant
      offset of each relay in its height/cross/along frame; an ephemeris error that comes from a TDRS
      orbit error drifts along track (a 5-m height error drifts 50-190 m a day, depending on the velocity error that comes with it), so a model of that kind is
      larger over a 37-h arc.
  S9-24h:
    maneuver_planning_mmps: 3.6
    thruster_calibration_mmps: 4.3
    relative_pos_m: 348.527
    relative_vel_mmps: 9.033
    note: >
      Planning agrees. Thruster calibration and relative velocity: EPHERTDR (two thirds of ours) and
      the schedule; the sparser schedule (S9-24h-sparse) brings both within a factor 2. The seed's
      24-h reversal (S9, no DSN range, far better than S8) appears with that schedule
      (S8-24h-sparse against S9-24h-sparse), not with our full one.
  S9-37h:
    maneuver_planning_mmps: 6.4
    thruster_calibration_mmps: 4.9
    relative_pos_m: 537.977
    relative_vel_mmps: 6.400
    note: >
      Schedule and TDRS ephemeris: the sparser schedule (S9-37h-sparse) raises the planning figure by
      half (to about half the seed's) and the relative position by nearly two, and then, as in the
      seed, the 37-h arc without DSN range is worse than with it (S8-37h-sparse). The thruster
      calibration is EPHERTDR's, as for S8-37h (S9-37h-eph3).

# srtfs example: a two-stage 4 in high-power rocket, CTI M1670 booster and CTI L1395 sustainer
# (both Pro75), flown from Spaceport America. Figures (docs/stages.md explains the keys):
#   motors     motors/Cesaroni_M1670.eng and motors/Cesaroni_4895L1395-P.eng (motors/README.md)
#   booster    1.3 m of 4 in airframe with 4 fins, 3.2 kg of airframe, interstage and fins plus
#              the M1670 case (5.231 − 3.101 kg) = 5.3 kg dry; pitch inertia ≈ m L²/12
#   sustainer  2.0 m, ogive nose, 4 smaller fins; 4.5 kg of airframe, avionics and recovery plus
#              the L1395 case (4.323 − 2.475 kg) = 6.35 kg dry
#   stack      17.2 kg at liftoff, CG 2.02 m and CP 2.41 m from the nose tip: 3.8 calibers
#   aero       the booster's tables are the whole stack's (what RASAero reports for the stack):
#              Barrowman CN_alpha and CP of the nose, booster fins and sustainer fins summed;
#              CP from the stack's nose tip. The sustainer flies on Barrowman from its geometry.
#   staging    separation 1 s after the booster burns out; the sustainer lights 2 s later if
#              it is within 20° of vertical, faster than 40 m/s and above 300 m AGL
#   recovery   booster: one chute at apogee; sustainer: drogue at apogee, main at 1000 ft with
#              a 2 % chance it fails to open
name: two_stage
site:
  latitude: 32.99 deg
  longitude: -106.97 deg
  elevation: 1400 m
  temperature: 30 degC
  pressure: 86000 Pa
launch:
  rail_length: 5.2 m
  elevation: 87 deg
  azimuth: 90 deg
wind:
  speed: 4 m/s
  direction: 270 deg
  reference_height: 10 m
  profile: power_law
  turbulence_intensity: 0.1
stages:
  - name: booster
    rocket:
      diameter: 4 in
      length: 1.3 m
      dry_mass: 5.3 kg
      dry_cg: 0.75 m                 # from the booster's own top (the interstage)
      dry_pitch_inertia: 0.75 kg m^2
      aerodynamics:                  # the whole stack (sustainer on top), CP from its nose tip
        cd: 0.52
        cn_alpha: {mach: [0.0, 0.5, 0.8, 1.1, 1.5, 2.0, 3.0],
                   value: [23.7, 24.3, 25.5, 27.3, 29.6, 22.8, 16.0]}
        cp: {mach: [0.0, 0.5, 0.8, 1.1, 1.5, 2.0, 3.0],
             value: [2.41, 2.41, 2.42, 2.44, 2.45, 2.41, 2.32]}
    motor:
      thrust_curve: motors/Cesaroni_M1670.eng
      position: 1.3 m                # nozzle exit at the booster's aft end
    separation: {trigger: burnout, delay: 1 s}
    recovery:
      - {name: booster_chute, cd_area: 1.2 m^2, deploy: apogee, delay: 1 s}
    tumble_cd_area: 0.16 m^2         # its drag area while no recovery device is open
  - name: sustainer
    rocket:
      diameter: 4 in
      length: 2.0 m
      dry_mass: 6.35 kg
      dry_cg: 1.1 m
      dry_pitch_inertia: 2.1 kg m^2
      aerodynamics:
        barrowman: true
        cd: 0.45
      geometry:
        nose: {shape: ogive, length: 0.45 m}
        fins: {count: 4, root_chord: 0.2 m, tip_chord: 0.08 m, span: 0.1 m, sweep: 0.12 m,
               position: 1.78 m, thickness: 3 mm}
    motor:
      thrust_curve: motors/Cesaroni_4895L1395-P.eng
      position: 2.0 m
    ignition: {delay: 2 s, max_tilt: 20 deg, min_speed: 40 m/s, min_altitude: 300 m,
               failure_probability: 0.01}
    recovery:
      - {name: drogue, cd_area: 0.3 m^2, deploy: apogee, delay: 1 s}
      - {name: main, cd_area: 4 m^2, deploy: altitude, altitude: 1000 ft,
         failure_probability: 0.02}
simulation:
  flights: 500
  seed: 2026
  dt: 0.01 s
  descent_dt: 0.05 s
  output_dt: 0.1 s
  keep_trajectories: 200
  max_time: 1800 s
uncertainty:
  dispersions:
    launch.elevation: {distribution: normal, sigma: 0.5 deg}
    launch.azimuth: {distribution: normal, sigma: 2 deg}
    wind.speed: {distribution: uniform, low: 1 m/s, high: 7 m/s}
    wind.direction: {distribution: normal, sigma: 15 deg}

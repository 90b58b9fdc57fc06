name: calisto
site:
  latitude: 32.990254 deg
  longitude: -106.974998 deg
  elevation: 1400 m
launch:
  rail_length: 3.8632 m
  elevation: 85 deg
  azimuth: 0 deg
wind:
  speed: 5.0 m/s
  direction: 270.0 deg
  profile: constant
atmosphere:
  model: standard
rocket:
  diameter: 0.127 m
  length: 2.532656 m
  dry_mass: 16.241 kg
  dry_cg: 1.38283 m
  dry_pitch_inertia: 7.8645 kg m^2
  aerodynamics:
    barrowman: true
    cd_power_off: ../../../shared/data/aero/calisto_cd_power_off.csv
    cd_power_on: ../../../shared/data/aero/calisto_cd_power_on.csv
  geometry:
    nose:
      shape: von_karman
      length: 0.55829 m
    fins:
      count: 4
      root_chord: 0.120 m
      tip_chord: 0.060 m
      span: 0.110 m
      sweep: 0.060 m
      position: 2.32756 m
      thickness: 3 mm
    boattail:
      length: 0.060 m
      aft_diameter: 0.087 m
      position: 2.472656 m
motor:
  thrust_curve: ../../../shared/data/motors/Cesaroni_M1670.eng
  position: 2.533 m
  propellant_mass: 2.9559 kg
  propellant_cg: 2.136 m
recovery:
- name: drogue
  cd_area: 1.0 m^2
  deploy: apogee
  delay: 1.5 s
- name: main
  cd_area: 10.0 m^2
  deploy: altitude
  altitude: 800 m
  delay: 1.5 s
simulation:
  flights: 1
  seed: 2017
  dt: 0.01 s
  descent_dt: 0.05 s
  output_dt: 0.1 s
  keep_trajectories: 1000
  max_time: 1800 s
uncertainty:
  dispersions:
    rocket.dry_mass:
      distribution: normal
      sigma: 0.25 kg
    launch.elevation:
      distribution: normal
      sigma: 0.5 deg
    wind.speed:
      distribution: uniform
      low: 2 m/s
      high: 8 m/s
    wind.direction:
      distribution: normal
      sigma: 15 deg
    motor.thrust_scale:
      distribution: normal
      mean: 1.0
      sigma: 0.03
    rocket.aerodynamics.cd_scale:
      distribution: normal
      mean: 1.0
      sigma: 0.05
    recovery.main.cd_area:
      distribution: uniform
      half_width: 10 %
  noise:
    motor.thrust_scale:
      process: gaussian
      sigma: 0.01
    rocket.aerodynamics.cd_scale:
      process: uniform
      half_width: 0.02
    atmosphere.density_scale:
      process: wiener
      sigma: 0.002

# The station alone (scripts/simulate_station.py): read with Drake's yaml_load_typed
# into w2s_drake.station.station.StationConfig; fields left out keep their defaults.
plant:
  time_step: 0.002
  discrete_contact_approximation: sap
gripper_width0: 0.08
wrist_camera:
  width: 160
  height: 120

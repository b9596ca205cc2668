description: >
  Attentive, experienced driver of a heavy wheeled vehicle following a path: single-point preview
  (pure pursuit on the driver's steady-state model of the vehicle), reaction delay and neuromuscular
  lag. The values are typical of published preview driver models; none is fitted to a person.
period_s: {value: 0.01, source: "assumed: 100 Hz sampling of the driver's perception, short against the 0.2 s reaction delay"}
preview_time_s: {value: 2.0, source: "assumed: inside the 0.5-2.5 s range of preview driver models, at the long end as for heavy vehicles; checked: with 1 s the driver-vehicle loop through the SIL actuator limit-cycles after a 105 mm shot, with 2 s it is well damped and follows the bundled double lane change within 0.6 m (foma_control/MODEL_NOTES.md)"}
min_preview_distance_m: {value: 5.0, source: "assumed: the driver looks at least about one vehicle length ahead at low speed"}
gain: {value: 1.0, source: "assumed: the driver's internal model of the vehicle is exact (steady-state cornering of the scenario's vehicle)"}
reaction_delay_s: {value: 0.2, source: "assumed: 0.15-0.3 s perception-reaction delay of an expecting, attentive driver in closed-loop steering models"}
neuromuscular_time_constant_s: {value: 0.1, source: "assumed: 0.1 s first-order neuromuscular (arm and steering wheel) lag, typical of driver models"}
max_wheel_angle_rad: {value: 0.6, source: "assumed: about 34 deg road-wheel lock of a heavy 8x8"}

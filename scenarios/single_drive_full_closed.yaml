description: >
  Screw single drive with a full-closed position loop: the position feedback of motor A comes
  from a linear scale on the table (x_table converted to motor angle by 1/r_A) instead of the
  motor encoder; the velocity loop keeps the motor encoder. Only the wiring differs from
  single_drive.yaml: the scale node and one connection.
parameter_files: [params/feed_axis.yaml]
experiment: {start: 0 s, stop: 6 s, step: 1e-4 s, output_interval: 1e-3 s, master: gauss-seidel}
nodes:
  command:
    type: feed_profile
    parameter_sets: [transmission]
    parameters: {shape: constant, speed: 5 mm/s, split: 0}
  motorA:
    type: motor_loop
    parameter_sets: [motor_A, drive_gains]
    inputs: {omega_ff: 0 rad/s}
  screw:
    type: screw_beam
    parameter_sets: [screw_A]
    inputs: {F_cut: 0 N}
  scale:
    type: gain                                # table scale read as motor angle: theta = x / r_A
    parameters: {k: 1256.6370614359173}       # 1/r_A = 2 pi / lead = 2 pi / 5 mm  [rad/m]
  friction:
    type: lugre
    parameter_sets: [table_rail_friction]
connections:
  - command.theta_A -> motorA.theta_ref
  - screw.x_table -> scale.u
  - scale.y -> motorA.theta_fb                # full-closed loop: table scale
  - screw.omega_m -> motorA.omega_fb          # velocity loop: motor encoder
  - motorA.torque -> screw.torque
  - screw.v_table -> friction.v
  - friction.F -> screw.F_friction
record: [screw.v_table, command.v_ref, screw.x_table, command.x_ref, friction.F, motorA.torque]

description: >
  Stick-slip test rig for the creep analysis: a 1 kg mass with LuGre friction (the parameters
  of Canudas de Wit et al. 1995, with sigma2 raised to 2 N*s/m) pulled through a 20 N/m spring whose far end moves
  at the commanded speed (command.slope). It sticks and slips at low speed, slides smoothly
  at high speed.
experiment: {start: 0 s, stop: 20 s, step: 1e-3 s, output_interval: 1e-2 s}
nodes:
  command: {type: ramp, parameters: {slope: 0.1 m/s}}
  spring:
    type: spring_damper
    parameters: {k: 20 N/m}
    inputs: {v2: 0 m/s}
  friction:
    type: lugre
    parameters: {sigma0: 1e5 N/m, sigma1: 316.2 N*s/m, sigma2: 2 N*s/m, Fc: 1 N, Fs: 1.5 N, vs: 1e-3 m/s}
  net: {type: sum, parameters: {signs: "+-"}}
  body: {type: mass, parameters: {m: 1 kg}}
connections:
  - command.y -> spring.x2
  - body.x -> spring.x1
  - body.v -> spring.v1
  - body.v -> friction.v
  - spring.F -> net.in1
  - friction.F -> net.in2
  - net.out -> body.F
record: [body.v, command.y]

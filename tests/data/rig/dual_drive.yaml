description: >
  Test rig for crawlerfeed reproduce (dual): a 1 kg mass with LuGre friction (Fs 1.2 N) pulled
  through a 20 N/m spring whose far end follows the feed command's position x_ref.
experiment: {start: 0 s, stop: 12 s, step: 1e-3 s, output_interval: 1e-2 s}
nodes:
  command: {type: feed_profile, parameters: {speed: 50 mm/s, r_A: 1 m/rad, r_B: 1 m/rad}}
  spring:
    type: spring_damper
    parameters: {k: 20 N/m}
    inputs: {v2: 0 m/s}
  friction:
    type: lugre
    parameters: {sigma0: 1e5 N/m, sigma1: 316.2 N*s/m, sigma2: 2 N*s/m, Fc: 1 N, Fs: 1.2 N, vs: 1e-3 m/s}
  net: {type: sum, parameters: {signs: "+-"}}
  body: {type: mass, parameters: {m: 1 kg}}
connections:
  - command.x_ref -> spring.x2
  - body.x -> spring.x1
  - body.v -> spring.v1
  - body.v -> friction.v
  - spring.F -> net.in1
  - friction.F -> net.in2
  - net.out -> body.F
record: [body.v, command.v_ref]

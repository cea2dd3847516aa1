# A desk-scale 6-joint arm with a parallel-jaw gripper, for tasks at the scale of Gymnasium-Robotics
# Fetch and panda-gym (5 cm cubes, 0.05 m success thresholds): hand-written source of truth.
# `armenv model urdf` turns it into desk_arm6_gripper.urdf and urdf2mjcf, with
# desk_arm6_gripper_controllers.yaml, into desk_arm6_gripper.xml (scripts/regen_models.sh).
#
# Units: m, rad, kg, N·m, N, rad/s, m/s. DH convention as paper_arm5.yaml (standard/distal,
# H(i-1,i) = Rz(θ) Tz(d) Tx(a) Rx(α), θ = theta_offset + q; link i's shapes in DH frame i).
#
# The structure is the usual anthropomorphic arm with a wrist whose three axes meet:
# - joint 1, the waist, about the vertical z0; d1 = 0.2 puts the shoulder on a 0.1 m base and a
#   0.1 m turret; α1 = π/2 turns the shoulder axis horizontal (z1 = -y0);
# - joint 2, the shoulder: a2 = 0.35, the upper arm along x2;
# - joint 3, the elbow, parallel to the shoulder; θ offset π/2 with α3 = π/2 turn z3 onto x2, so
#   at q = 0 the forearm continues the upper arm;
# - joint 4 rolls the wrist about the forearm at its end (d4 = 0.3, the forearm's length along z3),
#   α4 = -π/2; joint 5 pitches the wrist (α5 = π/2 brings z5 back along the forearm); joint 6
#   rolls the flange, d6 = 0.08 out from the wrist centre.
# At q = 0 the arm is stretched out horizontally along x0 with the approach axis z6 = x0; the
# grip point is 0.35 + 0.3 + 0.08 + 0.0475 = 0.78 m from the shoulder (reach about 0.8 m).
#
# Masses (given directly, as light aluminium links with motors would weigh): 2.0 kg base, 3.75 kg
# moving arm (0.8 turret, 1.3 upper arm and elbow, 0.8 forearm, 0.3 + 0.25 + 0.15 wrist and
# flange) and 0.09 kg of fingers: 5.8 kg in all.
# Worst static gravity torques, arm horizontal (g = 9.81; `armenv model table` prints them):
#   shoulder 12.1 N·m -> limit 30 (2.5x); elbow 3.8 -> 10 (2.6x); wrist pitch 0.3 -> 3 (10x);
#   waist, forearm roll and flange roll: none (vertical or rolling axes) -> 20, 3 and 1.
# Velocity limits 2.5 rad/s (waist, shoulder, elbow) and 3 rad/s (wrist); damping 0.05 N·m·s/rad.
# The forearm ends 0.05 short of the wrist centre and the wrist pitches ±2.0 rad, so the wrist,
# flange and fingers never cut into the forearm (SimGripper.DeskArmGainsHoldRandomPoses draws
# contact-free poses; at ±2.2 with a full-length forearm every pitched pose touched).
name: desk_arm6_gripper

joints:
  - name: waist
    type: revolute
    dh: {a: 0, alpha: pi/2, d: 0.2, theta_offset: 0}
    limits: {lower: -pi, upper: pi, velocity: 2.5, effort: 20}
    dynamics: {damping: 0.05, friction: 0}
  - name: shoulder
    type: revolute
    # from slightly below horizontal forward, over the top, to slightly below backward
    dh: {a: 0.35, alpha: 0, d: 0, theta_offset: 0}
    limits: {lower: -0.3, upper: 3.4415926535897933, velocity: 2.5, effort: 30}
    dynamics: {damping: 0.05, friction: 0}
  - name: elbow
    type: revolute
    dh: {a: 0, alpha: pi/2, d: 0, theta_offset: pi/2}
    limits: {lower: -2.6, upper: 2.6, velocity: 2.5, effort: 10}
    dynamics: {damping: 0.05, friction: 0}
  - name: forearm_roll
    type: revolute
    dh: {a: 0, alpha: -pi/2, d: 0.3, theta_offset: 0}
    limits: {lower: -pi, upper: pi, velocity: 3.0, effort: 3}
    dynamics: {damping: 0.05, friction: 0}
  - name: wrist_pitch
    type: revolute
    dh: {a: 0, alpha: pi/2, d: 0, theta_offset: 0}
    # ±2.0: the flange's rim clears the forearm's end (at ±2.2 it would cut into it)
    limits: {lower: -2.0, upper: 2.0, velocity: 3.0, effort: 3}
    dynamics: {damping: 0.05, friction: 0}
  - name: flange_roll
    type: revolute
    dh: {a: 0, alpha: 0, d: 0.08, theta_offset: 0}
    limits: {lower: -pi, upper: pi, velocity: 3.0, effort: 1}
    dynamics: {damping: 0.05, friction: 0}

links:
  - name: base
    color: [0.3, 0.3, 0.33, 1]
    shapes:
      # a puck of radius 0.08 standing on the floor (or desk) under the waist axis
      - cylinder: {radius: 0.08, height: 0.1, axis: z}
        origin: {xyz: [0, 0, 0.05]}
        mass: 2.0
  - name: turret
    color: [0.85, 0.85, 0.88, 1]
    shapes:
      # from the base's top (z0 = 0.1) to the shoulder (z0 = 0.2); y1 = z0
      - cylinder: {radius: 0.06, height: 0.1, axis: y}
        origin: {xyz: [0, -0.05, 0]}
        mass: 0.8
  - name: upper_arm
    color: [0.95, 0.55, 0.15, 1]
    shapes:
      # from the shoulder (x2 = -0.35) to the elbow (x2 = 0), and the elbow's housing
      - cylinder: {radius: 0.04, height: 0.35, axis: x}
        origin: {xyz: [-0.175, 0, 0]}
        mass: 1.0
      - sphere: {radius: 0.045}
        mass: 0.3
  - name: forearm
    color: [0.85, 0.85, 0.88, 1]
    shapes:
      # from the elbow (z3 = 0) to 0.05 short of the wrist centre (z3 = 0.3), so the pitching
      # wrist clears it
      - cylinder: {radius: 0.035, height: 0.25, axis: z}
        origin: {xyz: [0, 0, 0.125]}
        mass: 0.8
  - name: wrist_1
    color: [0.95, 0.55, 0.15, 1]
    shapes:
      # the wrist centre, where joints 4, 5 and 6 meet
      - sphere: {radius: 0.04}
        mass: 0.3
  - name: wrist_2
    color: [0.85, 0.85, 0.88, 1]
    shapes:
      # outside the wrist sphere (z5 = 0.04) to the flange (z5 = 0.06)
      - cylinder: {radius: 0.03, height: 0.02, axis: z}
        origin: {xyz: [0, 0, 0.05]}
        mass: 0.25
  - name: flange
    color: [0.3, 0.3, 0.33, 1]
    shapes:
      # the flange and palm, z6 from -0.02 to 0; the fingers stand on its face
      - cylinder: {radius: 0.04, height: 0.02, axis: z}
        origin: {xyz: [0, 0, -0.01]}
        mass: 0.15

# the gripper's mount: the flange face (DH frame 6's origin); the tool frame is generated between
# the pads
tool: {name: tool, link: flange, xyz: [0, 0, 0]}

# a Panda-hand-like gripper: 0.08 m stroke (a 5 cm cube with room to spare), aluminium fingers
# 0.06 m long, pads 0.025 m long (grip point 0.0475 m out), grip force limit 20 N (each pad
# squeezes with 10 N: with friction 1, 2 x 10 N holds a 1 kg cube, 9.8 N, twice over), 0.1 m/s a
# finger (opens fully in 0.4 s)
end_effector:
  type: parallel_jaw
  name: gripper
  stroke: 0.08
  finger: {size: [0.02, 0.012, 0.06]}
  pad: {size: [0.02, 0.006, 0.025]}
  density: 2700
  limits: {velocity: 0.1, effort: 20}
  dynamics: {damping: 1}
  color: [0.2, 0.2, 0.22, 1]

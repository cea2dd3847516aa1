# The paper arm (paper_arm5.yaml, whose comments give the reasons for every number of the arm
# below, copied unchanged: spec_test checks they are the same) with a parallel-jaw gripper sized
# to it. `armenv model urdf` turns it into paper_arm5_gripper.urdf and urdf2mjcf, with
# paper_arm5_gripper_controllers.yaml, into paper_arm5_gripper.xml (scripts/regen_models.sh).
#
# The gripper (docs/spec_and_model.md "Robot spec format", end_effector): its fingers mount on link 5's free end
# face (the tool point, 0.3 m across) and slide along ±y5; the grip point (the `tool` frame and
# site) is between the pads, 0.21 m out along the roll axis z5.
# - stroke 0.24 m: the widest pad gap, for objects up to about 0.2 m at this arm's scale (its
#   reach is 3.3 m, 11 times a desk arm's; a 0.2 m cube is a Fetch 5 cm cube scaled alike);
# - fingers 0.08 x 0.03 x 0.25 m and pads 0.08 x 0.02 x 0.08 m at the paper's density 1024
#   kg/m³: 0.61 + 0.13 = 0.75 kg a finger, so the arm's gravity torques grow by under 2 %
#   (joint 2: 2 x 0.75 kg x 9.81 x 3.26 m = 48 N·m of 2493) and its effort limits stand;
# - grip force limit 200 N (each pad squeezes with 100 N, gripper_mjcf_test): holds a 0.2 m cube
#   of density 1000 (8 kg, 78 N) with a friction coefficient of 0.4 or more (2 x 100 x 0.4 = 80 N);
# - 0.2 m/s a finger: opens fully in 0.6 s.
name: paper_arm5_gripper

joints:
  - name: base_link_link_01
    type: revolute
    dh: {a: 0, alpha: pi/2, d: 1.2, theta_offset: 0}
    limits: {lower: -pi, upper: pi, velocity: 2.0, effort: 2000}
    dynamics: {damping: 1.0, friction: 0}
  - name: link_01_link_02
    type: revolute
    # shoulder: from slightly below horizontal forward, over the top, to slightly below backward
    dh: {a: 0.8, alpha: 0, d: 0, theta_offset: 0}
    limits: {lower: -0.25, upper: 3.3915926535897933, velocity: 2.0, effort: 5000}
    dynamics: {damping: 1.0, friction: 0}
  - name: link_02_link_03
    type: revolute
    dh: {a: 0.8, alpha: 0, d: 0, theta_offset: 0}
    limits: {lower: -2.6, upper: 2.6, velocity: 2.0, effort: 2500}
    dynamics: {damping: 1.0, friction: 0}
  - name: link_03_link_04
    type: revolute
    dh: {a: 0, alpha: pi/2, d: 0, theta_offset: pi/2}
    limits: {lower: -2.6, upper: 2.6, velocity: 2.0, effort: 800}
    dynamics: {damping: 1.0, friction: 0}
  - name: link_04_link_05
    type: continuous
    dh: {a: 0, alpha: 0, d: 1.05, theta_offset: 0}
    limits: {velocity: 3.0, effort: 100}
    dynamics: {damping: 1.0, friction: 0}

links:
  - name: base_link
    color: [0.35, 0.35, 0.38, 1]
    shapes:
      # the cube of edge 1 standing on the floor, centred under joint 1
      - box: {size: [1, 1, 1]}
        origin: {xyz: [0, 0, 0.5]}
        density: 1024
    reference: {source: Table 5, mass: 1024, inertia_diagonal: [170.667, 170.667, 170.667], about: com}
  - name: link_01
    color: [0.15, 0.3, 0.6, 1]
    shapes:
      # turret: vertical cylinder from the cube's top (z0 = 1) to the shoulder (z0 = 1.2);
      # DH frame 1 has y1 = z0, so it lies along -y1. Table 5 gives no shape for link 1 and its
      # row fits no uniform cylinder of density 1024 (model table reports why).
      - cylinder: {radius: 0.15, height: 0.2, axis: y}
        origin: {xyz: [0, -0.1, 0]}
        density: 1024
    reference: {source: Table 5, mass: 9.655, inertia_diagonal: [13.235, 13.235, 9.655], about: link_origin}
  - name: link_02
    color: [0.9, 0.55, 0.1, 1]
    shapes:
      # from joint 2 (x2 = -0.8) to joint 3 (x2 = 0)
      - cylinder: {radius: 0.15, height: 0.8, axis: x}
        origin: {xyz: [-0.4, 0, 0]}
        density: 1024
    reference: {source: Table 5, mass: 57.906, inertia_diagonal: [12.679, 12.679, 0.651], about: link_origin}
  - name: link_03
    color: [0.95, 0.75, 0.2, 1]
    shapes:
      # from joint 3 (x3 = -0.8) to joint 4 (x3 = 0)
      - cylinder: {radius: 0.15, height: 0.8, axis: x}
        origin: {xyz: [-0.4, 0, 0]}
        density: 1024
    reference: {source: Table 5, mass: 57.906, inertia_diagonal: [12.679, 12.679, 0.651], about: link_origin}
  - name: link_04
    color: [0.9, 0.55, 0.1, 1]
    shapes:
      # from joint 4 (z4 = 0) along the roll axis to z4 = 0.8
      - cylinder: {radius: 0.15, height: 0.8, axis: z}
        origin: {xyz: [0, 0, 0.4]}
        density: 1024
    reference: {source: Table 5, mass: 57.906, inertia_diagonal: [12.679, 12.679, 0.651], about: link_origin}
  - name: link_05
    color: [0.75, 0.15, 0.15, 1]
    shapes:
      # the end piece: z5 from -0.25 to 0, its free end at DH frame 5
      - cylinder: {radius: 0.15, height: 0.25, axis: z}
        origin: {xyz: [0, 0, -0.125]}
        density: 1024
    reference: {source: Table 5, mass: 18.056, inertia_diagonal: [0.479, 0.479, 0.204], about: link_origin}

# the gripper's mount: the free end of link 5 (DH frame 5's origin); the tool frame itself is
# generated between the pads
tool: {name: tool, link: link_05, xyz: [0, 0, 0]}

# the gripper on the tool point (fingers along ±y5, approach +z5)
end_effector:
  type: parallel_jaw
  name: gripper
  stroke: 0.24
  finger: {size: [0.08, 0.03, 0.25]}
  pad: {size: [0.08, 0.02, 0.08]}
  density: 1024
  limits: {velocity: 0.2, effort: 200}
  dynamics: {damping: 10}
  color: [0.2, 0.2, 0.22, 1]

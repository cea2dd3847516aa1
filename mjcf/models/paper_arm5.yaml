# The 5-joint arm of Ranaivoson & Rakotomiraho, "A modeling approach of manipulator robot to use
# in reinforcement learning control" (../shared/seed): hand-written source of truth.
# `armenv model urdf` turns it into paper_arm5.urdf (scripts/regen_models.sh regenerates it) and
# `armenv model table` prints its DH table, transforms and link inertias against Table 5.
#
# Units: m, rad, kg, kg/m³, N·m, rad/s. Angles may be written as pi expressions ("pi/2").
# DH convention (the paper's Table 1, standard/distal): H(i-1,i) = Rz(θ) Tz(d) Tx(a) Rx(α),
# θ = theta_offset + q. Link i's shapes are placed in DH frame i (frame 0 = base frame, on the
# floor under joint 1's axis, z up).
#
# Why these DH numbers (the paper gives only the structure of Table 1 and the shapes of Table 5):
# - joint 1 is the vertical waist axis z0. It sits on the base cube (edge 1, so its top face is
#   at z = 1) and carries link 1, a turret cylinder of height 0.2 on top of the cube. a1 = 0 so the
#   shoulder axis meets the waist axis (Fig. 1 shows the arm rising from the middle of the base);
#   d1 = 1 + 0.2 = 1.2 puts the shoulder at the turret's top face, high enough that the radius-0.15
#   link 2 clears the cube (its underside is at 1.05 when horizontal). α1 = π/2 turns the next
#   axis horizontal.
# - joints 2 and 3 are parallel (α2 = α3 = 0, Table 1); a2 = a3 = 0.8 are the lengths of the
#   0.8-high cylinders of links 2 and 3, which lie along x2 and x3 with DH frame i at their far
#   end (the next joint), so Table 5's "about the link frame at the cylinder's end" applies.
# - joint 4 is parallel to joint 3 too (a4 = d4 = 0) and has Table 1's π/2 θ offset with
#   α4 = π/2: together they turn z4 onto x3, so at q = 0 link 4 continues straight along link 3.
#   Link 4's 0.8 cylinder lies along z4 starting at DH frame 4 (at the joint-4 axis).
# - joint 5 is the roll axis along link 4 and link 5 ("orthogonal to those of the others",
#   section 4.4). d5 = 0.8 + 0.25 = 1.05 puts DH frame 5 at the free end of link 5's 0.25
#   cylinder, which is where the tool point is.
# At q = 0 the arm is stretched out horizontally along x0 (the worst case for gravity).
#
# Effort limits hold the arm against gravity with the paper's Table 6 gains. Worst-case static
# gravity torques (g = 9.81, arm horizontal, masses from the shapes below):
#   joint 2: g·(57.906·(0.4 + 1.2 + 2.0) + 18.096·2.525) = 2493 N·m   -> limit 5000 (2.0x)
#   joint 3: g·(57.906·(0.4 + 1.2) + 18.096·1.725)        = 1215 N·m   -> limit 2500 (2.1x)
#   joint 4: g·(57.906·0.4 + 18.096·0.925)                 =  391 N·m   -> limit  800 (2.0x)
#   joints 1 and 5: no gravity torque (vertical axis; link 5's com lies on its roll axis);
#   joint 1 gets 2000 (= its Kp times 1 rad of error), joint 5 gets 100.
# With the paper's gains run as PD (ROS's missing i_clamp, see docs/env.md, Gains) the steady-state sag is
# τ/Kp: 2493/50000 = 0.050 rad (joint 2), 1215/20000 = 0.061 rad (3), 391/2000 = 0.196 rad (4),
# all within the limits above, so the controllers never saturate holding a pose.
# The paper gives no velocity limits, damping or friction: we choose 2 rad/s (3 for the roll
# joint), damping 1 N·m·s/rad and no friction.
#
# `reference` rows are the paper's Table 5, as printed (three decimals), for `model table` to
# compare against; cylinders are listed about the link-frame origin at their end, the cube about
# its centre.
name: paper_arm5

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

# the end-effector point: the free end of link 5 (DH frame 5's origin)
tool: {name: tool, link: link_05, xyz: [0, 0, 0]}

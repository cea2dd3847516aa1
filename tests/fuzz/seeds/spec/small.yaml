name: two_link
joints:
  - name: j1
    type: revolute
    dh: {a: 0.5, alpha: pi/2, d: 0.1, theta_offset: 0}
    limits: {lower: -1, upper: 1, velocity: 2, effort: 10}
  - name: j2
    type: prismatic
    dh: {a: 0, alpha: 0, d: 0.2, theta_offset: -pi/4}
    limits: {lower: 0, upper: 0.5, velocity: 1, effort: 100}
links:
  - name: base
    shapes: [{box: {size: [1, 1, 1]}, density: 10}]
  - name: l1
    shapes: [{cylinder: {radius: 0.1, height: 0.5, axis: x}, mass: 2, origin: {xyz: [1, 0, 0], rpy: [0, 1, 0]}}]
  - name: l2
    shapes:
      - sphere: {radius: 0.05}
        density: 1000
      - inertial: {mass: 1, com: [0, 0, 0.1], inertia: {ixx: 0.01, iyy: 0.01, izz: 0.01}}
    reference: {source: T, mass: 1.5, inertia_diagonal: [1, 1, 1], about: com}
tool: {link: l2, xyz: [0, 0, 0.2]}

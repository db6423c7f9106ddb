# bad robot: an R-R-S limb of 550 mm cannot reach a platform point 880 mm away
name: minimal 3-PRS
source:
  citation: test fixture, a minimal valid 3-PRS robot with one fault
gravity: [0, 0, -9.81 m/s^2]
materials:
  steel: {E: 210 GPa, nu: 0.3, rho: 7850 kg/m^3}
sections:
  body: {shape: hollow_rectangle, width: 100 mm, height: 80 mm, wall: 10 mm}
platform:
  mass: 100 kg
  center_of_mass: [0, 0, 0]
  inertia: [1.0, 1.0, 2.0]
pose:
  convention: ZXZ
  position: [p_x, p_y, p_z]
  angles: [psi, theta, phi]
  independent:
    p_x: {range: [-10 mm, 10 mm], home: 0 mm}
    p_y: {range: [-10 mm, 10 mm], home: 0 mm}
    p_z: {range: [775 mm, 975 mm], home: 875 mm}
limbs:
  - pattern: {names: [limb1, limb2, limb3], rotate_z: [0 deg, 120 deg, 240 deg]}
    chain:
      - joint:
          name: P
          type: R
          origin: {xyz: [350 mm, 0, 0]}
          axis: [0, 1, 0]
          actuated: true
      - link: {name: carriage, rigid: {mass: 0 kg}}
      - joint:
          name: R
          type: R
          origin: {rpy: [0, 0, 90 deg]}
          axis: [1, 0, 0]
          springs: {tx: 280 N/um, ty: 330 N/um, tz: 330 N/um, ry: 20 MN*m/rad, rz: 20 MN*m/rad}
      - link:
          name: body
          elastic: {material: steel, section: body, elements: 4}
      - joint:
          name: S
          type: S
          origin: {xyz: [0, 0, 550 mm]}
          spring_frame: parent
          springs: {tx: 23 N/um, ty: 23 N/um, tz: 623 N/um}
    platform_origin: {xyz: [250 mm, 0, 0]}

# a U joint's rotational springs in the leg frame, where its first axis turns with q2
# derived from robots/hexapod_6ups.yaml
# Generic 6-UPS Stewart-Gough platform of machine-tool size (no paper: a generic example).
# Frames: base O-xyz at the centre of the base joint circle, z up (vertical); platform P-uvw
# at the centre of the platform joint circle, parallel to the base frame at home.
# Legs: a U joint at the base (first axis radial, second tangential), a steel cylinder, the
# actuated and locked prismatic joint, a steel rod, and an S joint at the platform.
# Base joints at 120 k -/+ 10 deg on r_b = 500 mm, platform joints at 120 k -/+ 50 deg on
# r_p = 300 mm (odd legs: base -10, platform -50; even legs: base +10, platform +50), so the
# machine is three-fold symmetric about z and mirror symmetric about the xz plane.
name: Generic 6-UPS hexapod (Stewart-Gough platform)
source:
  citation: >-
    generic example: no paper. A Stewart-Gough platform of machine-tool size with the
    joint-placement pattern of tests/kin_robots.py::hexapod; every value below is assumed.
  assumed:
    - path: limbs[0].chain[0].joint.limits
      value: U q1, q2 [-45 deg, 45 deg], P stroke [0, 250 mm], S cone 45 deg
      reason: >-
        generic example: limits that contain the declared workspace (stroke 48-186 mm, U q1 -18.2 to 18.2 deg, q2 -22.6 to -14.1 deg, S cone 14.0-31.3 deg); a stroke below 0 would put the rod inside the cylinder beyond its end.
    - path: limbs
      value: base U joints at 120 k -/+ 10 deg on 500 mm, platform S joints at 120 k -/+ 50 deg on 300 mm, home height 800 mm
      reason: generic hexapod geometry (the usual pairing of a base joint pair with two neighbouring platform pairs).
    - path: materials.steel
      value: E 210 GPa, nu 0.3, rho 7850 kg/m^3
      reason: structural steel legs.
    - path: sections
      value: cylinder tube 100/80 mm, rod tube 60/40 mm
      reason: plausible actuator cylinder and piston rod of a machine-tool hexapod leg.
    - path: limbs[0].chain[1].link.elastic
      value: cylinder 450 mm from the U centre to the gland (the prismatic joint's frame origin), rod free length 300 mm + the P value from the gland to the S centre, 2 elements each
      reason: the leg is 866 mm at home, so the P value is 116 mm and the rod's free length 416 mm at home.
    - path: limbs[0].chain[2].joint.telescopic
      value: telescopic legs, rod 550 mm long, rigid overlap (free length 348..486 mm over the workspace box, so 64..202 mm of the rod inside the 450 mm cylinder)
      reason: >-
        a hexapod leg is a cylinder and a rod: the rod's free length is the leg length minus
        the cylinder's at every pose; its part inside the cylinder is taken as a rigid body
        carried by the rod at the gland (no compliance of its own, its mass and inertia kept).
    - path: limbs[0].chain[0].joint.springs
      value: tx 280, ty 330, tz 330 N/um, rz 20 MN*m/rad (the rotation about the normal of the two U axes)
      reason: the Sprint Z3's Table 1 revolute-joint magnitudes, reused for a generic Hooke joint.
    - path: limbs[0].chain[2].joint.springs
      value: tz 150 N/um (ball screw and nut, the locked actuator), tx ty 300 N/um, rx ry 5 MN*m/rad, rz 2 MN*m/rad
      reason: plausible ball-screw axial stiffness and guide-bushing stiffness of the telescopic leg.
    - path: limbs[0].chain[4].joint.springs
      value: tx ty 23 N/um, tz 623 N/um in the leg frame
      reason: the Sprint Z3's Table 1 spherical-joint magnitudes (tz along the leg).
    - path: platform
      value: 120 kg, CoM at the origin, inertia [3.7, 3.7, 7.35] kg*m^2
      reason: a 350 mm radius, 40 mm thick steel disc (7850 pi 0.35^2 0.04 = 121 kg; disc inertia).
    - path: payloads
      value: a 40 kg spindle, CoM 150 mm below the platform on its axis
      reason: a plausible motor spindle; it keeps the three-fold symmetry.
    - path: gravity
      value: [0, 0, -9.81 m/s^2]
      reason: the base is on the floor, z up.
    - path: limbs[0].chain[0].joint.initial
      value: odd legs [0.2366, -0.3173] rad, even legs [-0.2366, -0.3173] rad; P initial 116 mm
      reason: the U angles of the home pose (leg direction (-0.2702, -/+0.1928, 0.8) / 0.8661 in the mount frame).
  notes:
    - "Pose: XYZ convention (URDF rpy: rotations a, b, c about base x, y, z); all six coordinates independent."
    - "Ranges: x, y within 30 mm, z 770..830 mm, a, b, c within 3 deg."
gravity: [0, 0, -9.81 m/s^2]
materials:
  steel: {E: 210 GPa, nu: 0.3, rho: 7850 kg/m^3}
sections:
  cylinder: {shape: tube, outer_diameter: 100 mm, inner_diameter: 80 mm}
  rod: {shape: tube, outer_diameter: 60 mm, inner_diameter: 40 mm}
platform:
  mass: 120 kg
  center_of_mass: [0, 0, 0]
  inertia: [3.7 kg*m^2, 3.7 kg*m^2, 7.35 kg*m^2]
  reference_point: [0, 0, 0]
payloads:
  - {name: spindle, mass: 40 kg, center_of_mass: [0, 0, -150 mm], inertia: [0.4, 0.4, 0.1]}
pose:
  convention: XYZ
  position: [x, y, z]
  angles: [a, b, c]
  independent:
    x: {range: [-30 mm, 30 mm], home: 0 mm}
    y: {range: [-30 mm, 30 mm], home: 0 mm}
    z: {range: [770 mm, 830 mm], home: 800 mm}
    a: {range: [-3 deg, 3 deg], home: 0 deg}
    b: {range: [-3 deg, 3 deg], home: 0 deg}
    c: {range: [-3 deg, 3 deg], home: 0 deg}
branch: legs pointing up from the base to the platform, P values 116 mm at home (rod free length 416 mm)
limbs:
  - pattern: {names: [leg1, leg3, leg5], rotate_z: [-10 deg, 110 deg, 230 deg]}
    mount: {xyz: [0, 0, 0], rpy: [0, 0, 0]}
    chain: &ups_leg
      - joint:
          name: U
          type: U
          origin: {xyz: [500 mm, 0, 0]}        # B_i on the base circle, frame x radial
          axis: [1, 0, 0]
          axis2: [0, 1, 0]
          initial: [0.2366, -0.3173]
          limits: [[-45 deg, 45 deg], [-45 deg, 45 deg]]
          spring_frame: limb                   # the leg frame for all six: ambiguous
          springs: {tx: 280 N/um, ty: 330 N/um, tz: 330 N/um, rz: 20 MN*m/rad}
      - link:
          name: cylinder
          elastic: {material: steel, section: cylinder, elements: 2}
      - joint:
          name: P
          type: P
          origin: {xyz: [0, 0, 450 mm]}
          axis: [0, 0, 1]
          actuated: true
          initial: 116 mm
          telescopic: {rod_length: 550 mm, overlap: rigid}
          limits: [0 mm, 250 mm]
          springs: {tx: 300 N/um, ty: 300 N/um, tz: 150 N/um, rx: 5 MN*m/rad, ry: 5 MN*m/rad, rz: 2 MN*m/rad}
      - link:
          name: rod
          elastic: {material: steel, section: rod, elements: 2}
      - joint:
          name: S
          type: S
          cone: 45 deg
          origin: {xyz: [0, 0, 300 mm]}
          spring_frame: parent
          springs: {tx: 23 N/um, ty: 23 N/um, tz: 623 N/um}
    platform_origin: {xyz: [229.8133 mm, -192.8363 mm, 0]}   # r_p at -40 deg from the base joint's angle
    frame_joint: U
  - pattern: {names: [leg2, leg4, leg6], rotate_z: [10 deg, 130 deg, 250 deg]}
    mount: {xyz: [0, 0, 0], rpy: [0, 0, 0]}
    chain:
      - joint:
          name: U
          type: U
          origin: {xyz: [500 mm, 0, 0]}
          axis: [1, 0, 0]
          axis2: [0, 1, 0]
          initial: [-0.2366, -0.3173]
          limits: [[-45 deg, 45 deg], [-45 deg, 45 deg]]
          springs: {tx: 280 N/um, ty: 330 N/um, tz: 330 N/um, rz: 20 MN*m/rad}
      - link:
          name: cylinder
          elastic: {material: steel, section: cylinder, elements: 2}
      - joint:
          name: P
          type: P
          origin: {xyz: [0, 0, 450 mm]}
          axis: [0, 0, 1]
          actuated: true
          initial: 116 mm
          telescopic: {rod_length: 550 mm, overlap: rigid}
          limits: [0 mm, 250 mm]
          springs: {tx: 300 N/um, ty: 300 N/um, tz: 150 N/um, rx: 5 MN*m/rad, ry: 5 MN*m/rad, rz: 2 MN*m/rad}
      - link:
          name: rod
          elastic: {material: steel, section: rod, elements: 2}
      - joint:
          name: S
          type: S
          cone: 45 deg
          origin: {xyz: [0, 0, 300 mm]}
          spring_frame: parent
          springs: {tx: 23 N/um, ty: 23 N/um, tz: 623 N/um}
    platform_origin: {xyz: [229.8133 mm, 192.8363 mm, 0]}    # r_p at +40 deg from the base joint's angle
    frame_joint: U

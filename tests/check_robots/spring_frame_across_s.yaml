# an R joint's springs in a limb frame beyond the S joint, which turns freely about its axis
# derived from robots/sprint_z3.yaml
# Sprint Z3 3-PRS spindle head (paper: papers/sprint_z3_3PRS_elastodynamics.txt).
# Frames: base A-xyz with x along A->A_1 and z normal to the base plane; platform B-uvw with
# u along B->B_1; limb frame C_i-u_i v_i w_i with u_i the revolute axis and w_i along the limb
# body (the R joint's child frame below).
name: Sprint Z3 3-PRS spindle head
source:
  citation: >-
    Elastodynamic modeling and joint reaction prediction for 3-PRS PKM, J. Cent. South Univ.
    (2015) 22: Sprint Z3 head, Table 1 (geometry and joint stiffnesses), Section 4.2 (load).
  assumed:
    - path: limbs[0].chain[0].joint.limits
      value: P stroke [50 mm, 650 mm], R [-30 deg, 30 deg], S cone 60 deg
      reason: >-
        the paper gives no joint limits; chosen to contain the declared workspace with a margin (over it the stroke runs 109-588 mm, the R angle -16.7 to -7.4 deg, the S cone angle between the limb's and the platform's z axes 5.9-55.0 deg, at theta = 40 deg).
    - path: sections.limb_body
      value: hollow rectangle 100 mm (along u) x 80 mm (along v), wall 10 mm
      reason: >-
        Fig. 5 omits the cross-section dimensions of the non-uniform hollow limb body; one
        uniform box of plausible size for a 550 mm limb of a machine-tool head is used until
        the section is identified from Table 2.
    - path: materials.steel
      value: E 210 GPa, nu 0.3, rho 7850 kg/m^3
      reason: the paper gives no material; a structural steel is the usual limb material.
    - path: platform.mass
      value: 137.202 kg
      reason: >-
        "the gravity of the moving platform and limb structures at the top position is
        calculated as 178.65 kg" (Section 4.2): the physical machine keeps that total, with
        the limb bodies' own mass (steel, the assumed section: 7850 kg/m^3 x 3200 mm^2 x
        0.55 m = 13.816 kg each, 41.448 kg for three, under gravity and in every inertia)
        and the rest, 178.65 - 41.448 = 137.202 kg, on the platform at B. The paper's
        reading (all 178.65 kg at B, massless limbs; validation_notes.md, item 4) is the
        variant robots/sprint_z3_massless_limbs.yaml generated from this file, which the
        validation uses.
    - path: platform.center_of_mass
      value: [0, 0, 0]
      reason: the paper does not give the centre of mass of the moving load; B is assumed.
    - path: platform.inertia
      value: [2.14378 kg*m^2, 2.14378 kg*m^2, 4.28756 kg*m^2]
      reason: >-
        not given; a thin uniform disc of 137.202 kg and radius r_p = 250 mm
        (m r^2 / 4 about u, v; m r^2 / 2 about w).
    - path: gravity
      value: [+9.81 m/s^2, 0, 0]
      reason: >-
        the load acts "in the vertical direction (along x axis)" (Section 4.2) and Table 2's
        eps_px = +363.67 um is positive, so gravity points along +x of the base frame.
    - path: limbs[0].chain[1].link
      value: rigid carriage, 0 kg
      reason: >-
        carriage mass not given; with the actuator locked and rigid it is fixed to the base
        and its mass does not enter the model.
    - path: limbs[0].chain[3].link.elastic.elements
      value: 10
      reason: mesh of the limb body; Fig. 5's segments BD, DE, EC are not dimensioned.
    - path: limbs[0].chain[0].joint.initial
      value: 334.17 mm
      reason: >-
        assembly branch: carriage between the base plane and the platform. At home
        (p_z = 875 mm, theta = psi = 0) |C_i B_i| = l gives d = 0.875 - sqrt(0.55^2 - 0.1^2)
        = 0.33417 m; the other branch, d = 0.875 + 0.54083 = 1.41583 m, puts the carriage
        above the platform. The paper does not say which; the identification of Table 2
        (validation/sprint_z3/REPORT.md) finds only this branch can reach its eps_px.
    - path: limbs[0].chain[2].joint.initial
      value: -10.48 deg
      reason: >-
        limb tilt at home on that branch: the limb leans inward (towards the base z axis) by
        asin((r_b - r_p) / l) = asin(0.1 / 0.55) = 10.48 deg, a negative rotation about u.
  notes:
    - >-
      Table 1 also lists k_lu = 112, k_lv = 214, k_lw = 100, k_cu = 676, k_cv = 446,
      k_cw = 348 N/um, described as spring stiffnesses of the spherical joint in its local
      frame; they do not appear in the paper's Eqs. (15)-(16) for the joint reactions and
      are listed but unused here.
    - >-
      Table 1's rotational springs of the revolute joint are k_rv = k_rw = 20 MN*m/rad; the
      rotation about u (the R axis) is free.
    - >-
      Pose: Z-X-Z Euler angles (psi precession, theta nutation, phi rotation), Eq. (1);
      independent psi, theta, p_z; p_x, p_y, phi follow by loop closure (Eq. (4), phi = -psi).
      Stroke s = 200 mm is centred on the home p_z = 875 mm.
gravity: [9.81 m/s^2, 0, 0]
materials:
  steel: {E: 210 GPa, nu: 0.3, rho: 7850 kg/m^3}
sections:
  limb_body: {shape: hollow_rectangle, width: 100 mm, height: 80 mm, wall: 10 mm}
platform:
  mass: 137.202 kg
  center_of_mass: [0, 0, 0]
  inertia: [2.14378 kg*m^2, 2.14378 kg*m^2, 4.28756 kg*m^2]
  reference_point: [0, 0, 0]
pose:
  convention: ZXZ
  position: [p_x, p_y, p_z]
  angles: [psi, theta, phi]
  independent:
    psi:   {range: [0 deg, 360 deg], home: 0 deg}
    theta: {range: [0 deg, 40 deg], home: 0 deg}
    p_z:   {range: [775 mm, 975 mm], home: 875 mm}
branch: >-
  carriage between the base plane and the platform (P initial 334.17 mm at home; the other
  branch has the carriage above the platform at 1415.83 mm)
limbs:
  - pattern: {names: [limb1, limb2, limb3], rotate_z: [0 deg, 120 deg, 240 deg]}
    mount: {xyz: [0, 0, 0], rpy: [0, 0, 0]}      # rotated by beta_i about base z
    chain:
      - joint:
          name: P                      # guideway from A_i along base z; frame x radial
          type: P
          origin: {xyz: [350 mm, 0, 0]}    # A_i at r_b
          axis: [0, 0, 1]
          actuated: true               # ball screw: locked and rigid
          initial: 334.17 mm
          limits: [50 mm, 650 mm]
      - link: {name: carriage, rigid: {mass: 0 kg}}
      - joint:
          name: R                      # at C_i; frame x = u_i (tangential), z along the limb at q = 0
          type: R
          origin: {rpy: [0, 0, 90 deg]}
          axis: [1, 0, 0]
          initial: -10.48 deg
          limits: [-30 deg, 30 deg]
          spring_frame: limb
          springs: {tx: 280 N/um, ty: 330 N/um, tz: 330 N/um, ry: 20 MN*m/rad, rz: 20 MN*m/rad}
      - link:
          name: body
          elastic: {material: steel, section: limb_body, elements: 10}
      - joint:
          name: S                      # at B_i, l = 550 mm from C_i along w
          type: S
          cone: 60 deg
          origin: {xyz: [0, 0, 550 mm]}
          spring_frame: parent         # the limb frame (u, v, w)
          springs: {tx: 23 N/um, ty: 23 N/um, tz: 623 N/um}
    platform_origin: {xyz: [250 mm, 0, 0], rpy: [0, 0, 90 deg]}  # b_i at r_p; S child frame = limb frame at home
    frame_joint: S

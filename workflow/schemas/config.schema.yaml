$schema: "https://json-schema.org/draft/2020-12/schema"
title: sto pipeline config
description: >
  Config of the Snakemake workflow reproducing Meier & Bryson (1990). Each section is named
  after the rule that reads it. Units: time in 1/sqrt(Tmax/(m L^2)), D in link lengths L,
  angles in degrees, torque bounds in Tmax. Documented key by key in config/README.md.
type: object
additionalProperties: false
required: [cases, sweeps]

$defs:  # defaults sit beside each $ref (snakemake.utils.validate fills only those)
  mu:
    type: number
    exclusiveMinimum: 0
    description: Tip mass over link mass, mu = M/m (erratum 1 of the printed text; Eqs 1-2).
  us_max:
    type: number
    exclusiveMinimum: 0
    description: Shoulder torque bound |u_s| <= us_max (units of Tmax; Eq. 21).
  ue_max:
    type: number
    exclusiveMinimum: 0
    description: Elbow torque bound |u_e| <= ue_max (units of Tmax; Eq. 21).
  angle_deg:
    type: number
    minimum: -720
    maximum: 720
  case:
    type: object
    additionalProperties: false
    description: >
      One printed trajectory: the problem its Seed guess is computed for (rule seed) and
      the figure label solved by `sto case` (rule case). Give either distance or
      fixed_endpoints.
    required: [figure]
    oneOf:
      - required: [distance]
      - required: [fixed_endpoints]
    properties:
      figure:
        type: string
        pattern: "^[0-9]+[a-z]*$"
        description: >
          Figure label of the printed case in published_values.csv ("3a", "5", "15opt").
          The case's key must be its file stem, fig + two-digit number + suffix (fig03a,
          fig05, fig15opt).
      distance:
        type: number
        exclusiveMinimum: 0
        maximum: 4
        description: Given distance D of the tip, link lengths (corrected Eq. 5; free theta_e0).
      fixed_endpoints:
        type: object
        additionalProperties: false
        description: Joint angles at t0 and tf, degrees (Eqs 35-36).
        required: [theta_s_f_deg, theta_e_f_deg]
        properties:
          theta_s0_deg:
            $ref: "#/$defs/angle_deg"
            default: 0.0
            description: Shoulder angle theta_s(t0), degrees.
          theta_e0_deg:
            $ref: "#/$defs/angle_deg"
            default: 0.0
            description: Elbow angle theta_e(t0), degrees.
          theta_s_f_deg:
            $ref: "#/$defs/angle_deg"
            description: Shoulder angle theta_s(tf), degrees.
          theta_e_f_deg:
            $ref: "#/$defs/angle_deg"
            description: Elbow angle theta_e(tf), degrees (-360 for Fig. 3b).
      mu:
        $ref: "#/$defs/mu"
        default: 1.0
      us_max:
        $ref: "#/$defs/us_max"
        default: 1.0
      ue_max:
        $ref: "#/$defs/ue_max"
        default: 1.0
  sweep:
    type: object
    additionalProperties: false
    description: One sweep set of given distances D = d_start, d_start + d_step, ..., d_stop.
    properties:
      mu:
        $ref: "#/$defs/mu"
        default: 1.0
      us_max:
        $ref: "#/$defs/us_max"
        default: 1.0
      ue_max:
        $ref: "#/$defs/ue_max"
        default: 1.0
      d_start:
        type: number
        exclusiveMinimum: 0
        maximum: 4
        default: 0.1
        description: First given distance D/L of the sweep, link lengths.
      d_stop:
        type: number
        exclusiveMinimum: 0
        maximum: 4
        default: 4.0
        description: Last given distance D/L (included), link lengths; >= d_start.
      d_step:
        type: number
        exclusiveMinimum: 0
        default: 0.1
        description: Step of D/L, link lengths (the paper uses 0.1).

properties:
  cases:
    type: object
    description: >
      The printed trajectories, keyed by file stem (results/cases/<key>.json). The figures
      need every key listed as required.
    propertyNames:
      pattern: "^fig[0-9]{2}[a-z]*$"
    additionalProperties:
      $ref: "#/$defs/case"
    required: [fig03a, fig03b, fig05, fig06, fig07, fig08, fig09, fig11, fig12, fig14,
               fig15opt, fig15conv]
  sweeps:
    type: object
    description: >
      Sweep sets, keyed by name (results/sweeps/<name>.json). Fig. 4 draws the set with
      (mu, us_max, ue_max) = (1, 1, 1), Fig. 10 also (2, 1, 1), Fig. 13 also (1, 0.5, 1).
    propertyNames:
      pattern: "^[A-Za-z0-9_]+$"
    minProperties: 1
    additionalProperties:
      $ref: "#/$defs/sweep"
  figures:
    type: object
    additionalProperties: false
    default: {}
    description: Options of the figure rules (fig03 ... fig15).
    properties:
      dpi:
        type: integer
        minimum: 10
        maximum: 2000
        default: 200
        description: Resolution of the PNG figures, dots per inch (the PDF is vector).
  sweep_link:
    type: object
    additionalProperties: false
    default: {}
    description: >
      Options of the sweep_link rule (sto sweep-link, sto.arm.sweep.link): every sweep point
      becomes the best of its own sweep, the continuation from the other sets at the same D
      (a homotopy in mu, us_max, ue_max), the cases at its parameters and polish passes
      along D; optionally audited by a collocation multistart at every point.
    properties:
      audit_N:
        type: integer
        minimum: 0
        maximum: 2000
        default: 0
        description: >
          Mesh intervals of the every-point collocation audit (sto.arm.collocation,
          broad_multistart); 0 skips the audit. Where collocation is lower than the point by
          more than its mesh error |tf_N - tf_N/2| + 1e-3, STO restarts from its structure.
      compiled:
        type: boolean
        default: true
        description: >
          Compile the audit's IPOPT solver to machine code once (rule audit_solver, sto
          compile-solvers: CasADi's JIT with the system C compiler, about 8 s of gcc for
          audit_N = 40), loaded by every audit job: the same tf to rounding, about 3x
          faster solves.
          false: the uncompiled solver (no C compiler needed).
  crosscheck:
    type: object
    additionalProperties: false
    default: {}
    description: >
      Options of the crosscheck rule: every case and a subset of the sweep points solved
      again by direct collocation (sto.arm.collocation, CasADi + IPOPT, piecewise constant
      controls), compared with STO in results/crosscheck.parquet.
    properties:
      N:
        type: integer
        minimum: 10
        maximum: 2000
        default: 200
        description: >
          Mesh intervals of the collocation (tf / N each). The mesh error is estimated by
          one more solve on 2N intervals, |tf_N - tf_2N|.
      sweep_every:
        type: integer
        minimum: 1
        default: 5
        description: >
          Cross-check every K-th point of each sweep set (the 1st, (K+1)-th, ...); 1 checks
          every point.
      compiled:
        type: boolean
        default: true
        description: >
          Solve with IPOPT solvers compiled to machine code (sto crosscheck
          --compiled-solvers: CasADi's JIT with the system C compiler, about 8 s of gcc per
          solver, six solvers, once per machine, kept beside the audit's), the same tf to
          rounding and 4-8x faster cross-checks. false: uncompiled (no C compiler needed;
          the CI and smoke runs, whose meshes are coarse).
      case_multistart:
        type: boolean
        default: true
        description: >
          Solve the cases also from the default collocation multistart (true), not only
          warm from the STO record. false (the smoke runs, config/smoke.yaml): warm only,
          about 90 % less cross-check time; a lower minimum elsewhere (Fig. 12 beside
          Fig. 11) is then not looked for, and the report says so.
      mesh_study_N:
        type: integer
        minimum: 10
        maximum: 1000
        default: 200
        description: >
          The mesh study of the cases' resolved singular arcs (rule mesh_study) solves the
          collocation on N, 2N and 4N intervals and extrapolates (Richardson).
  atlas:
    type: object
    additionalProperties: false
    description: >
      The regime atlas (rules atlas_row, atlas_merge, atlas_figure, atlas_report; target
      `atlas`; sto.arm.atlas): tf and the optimal switching structure on a grid of D x a
      row parameter (mu, or us_max/ue_max). Absent: no atlas rules have inputs.
    required: [maps]
    properties:
      d_start:
        type: number
        exclusiveMinimum: 0
        maximum: 4
        default: 0.1
        description: First given distance D of every row (link lengths L).
      d_stop:
        type: number
        exclusiveMinimum: 0
        maximum: 4
        default: 3.95
        description: Last D of every row (always on the grid, even off the step).
      d_step:
        type: number
        exclusiveMinimum: 0
        default: 0.1
        description: Step in D (link lengths).
      anchor_step:
        type: number
        exclusiveMinimum: 0
        default: 0.5
        description: Global searches every this in D along each row (sto.arm.sweep).
      bisect_tol:
        type: number
        minimum: 1.0e-6
        maximum: 0.1
        default: 1.0e-3
        description: Width in D to which each regime boundary is bisected (link lengths).
      compare_sweeps:
        type: boolean
        default: false
        description: >
          The atlas report compares rows shared with the sweeps (results/sweeps.parquet,
          which then becomes an input) point by point.
      maps:
        type: object
        minProperties: 1
        description: One entry per atlas, named by its table results/atlas_<name>.parquet.
        additionalProperties:
          type: object
          additionalProperties: false
          required: [axis, values]
          properties:
            axis:
              enum: [mu, torque_ratio]
              description: >
                Row parameter: mu (tip mass / link mass, Eqs 1-2; both bounds ue_max) or
                torque_ratio (us_max / ue_max, at payload mu).
            values:
              type: array
              minItems: 1
              items: {type: number, minimum: 0}
              description: Row parameter values, ascending (mu >= 0; a ratio > 0).
            mu:
              type: number
              minimum: 0
              default: 1
              description: Payload of torque_ratio rows (M/m).
            ue_max:
              type: number
              exclusiveMinimum: 0
              default: 1
              description: Elbow torque bound of every row (Tmax).
  robots:
    type: object
    additionalProperties: false
    description: >
      The robots workflow (rules robot_solve, robot_table, robot_figure, robot_animation,
      robot_report; the default target when this section is present: config/robots.yaml,
      config/robots_smoke.yaml; sto.robots.moves): rest-to-rest moves of planar and URDF
      arms, STO without a guess, then the collocation warm from STO's answer. Absent: the
      robots rules have no inputs and the paper's run is the default target.
    required: [moves]
    properties:
      N:
        type: integer
        minimum: 10
        maximum: 2000
        default: 200
        description: >
          Mesh intervals of the collocation cross-check (its mesh error costs one more
          solve on 2N).
      moves:
        type: object
        minProperties: 1
        description: >
          One entry per move, keyed by its file stem (results/robots/<key>.json,
          paper_figures/robots/<key>.png, .gif).
        propertyNames:
          pattern: "^[A-Za-z][A-Za-z0-9_]*$"
        additionalProperties:
          type: object
          additionalProperties: false
          required: [robot, q0_deg, qf_deg]
          properties:
            robot:
              enum: [planar, panda, ur5]
              description: >
                planar (sto.robots.planar_urdf: unit rods, joints about z) or an arm of
                example-robot-data.
            links:
              type: integer
              minimum: 1
              maximum: 6
              default: 3
              description: Planar arms, number of links (unit length and mass, rod inertia).
            payload:
              type: number
              minimum: 0
              default: 0
              description: Planar arms, point mass at the tip (units of the link mass).
            joints:
              type: array
              items: {type: string}
              minItems: 1
              description: >
                URDF robots, the free joints in the order of q0_deg (default: every
                moving joint not locked, chain order).
            locked_deg:
              type: object
              additionalProperties: {type: number, minimum: -720, maximum: 720}
              description: Joints held still at these angles (deg); others not free at 0.
            gravity:
              type: number
              minimum: 0
              default: 9.80665
              description: Gravity along the base's -z (m/s^2; 0 for none).
            time_unit_s:
              type: number
              exclusiveMinimum: 0
              default: 1
              description: The unit of time T in seconds (tf is reported in T and in s).
            q0_deg:
              type: array
              minItems: 1
              items: {$ref: "#/$defs/angle_deg"}
              description: Rest configuration at t0, one angle per free joint (deg).
            qf_deg:
              type: array
              minItems: 1
              items: {$ref: "#/$defs/angle_deg"}
              description: Rest configuration at tf (deg).
            rough_tf:
              type: number
              exclusiveMinimum: 0
              default: 1
              description: A rough final time (units T) for the no-guess search's starts.
      map:
        type: object
        additionalProperties: false
        description: >
          The regime map of a planar arm (rules robot_map_part, robot_map_merge,
          robot_map_figure, robot_map_report; target `robots_map`, not part of `robots`;
          sto.robots.regime_map): tf against the given tip distance D (Eqs 33-36 for n
          links) with the optimal structure marked, the analogue of Fig. 4. Absent: the
          map's rules have no inputs.
        required: [d_start, d_stop, d_step]
        properties:
          links:
            type: integer
            minimum: 2
            maximum: 6
            default: 3
            description: Number of links (sto.robots.planar_urdf; unit length and mass, |tau_i| <= 1).
          payload:
            type: number
            minimum: 0
            default: 1
            description: Point mass at the tip (units of the link mass; mu of Eqs 1-2).
          gravity:
            type: number
            minimum: 0
            default: 0
            description: Gravity along -z (m/s^2); the planar arm's joints are about z.
          d_start:
            type: number
            exclusiveMinimum: 0
            description: First given tip distance D (link lengths).
          d_stop:
            type: number
            exclusiveMinimum: 0
            description: Last D (link lengths), below the reach (2 x links, the workspace diameter).
          d_step:
            type: number
            exclusiveMinimum: 0
            description: Step in D (link lengths).
          anchor_every:
            type: integer
            minimum: 1
            default: 5
            description: A no-guess search at every this many grid points (and the last).
          parts:
            type: integer
            minimum: 1
            default: 4
            description: >
              Jobs the grid is cut into, each starting at a no-guess point
              (sto.robots.regime_map.map_parts; fewer where there are fewer such points).

$schema: "https://json-schema.org/draft/2020-12/schema"
description: Pose6DAug workflow configuration. Every key is checked when the workflow loads; unknown keys are errors.
type: object
additionalProperties: false
properties:
  objects:
    type: object
    description: The object library (rule objects).
    additionalProperties: false
    default: {}
    properties:
      robosuite_assets:
        type: array
        description: robosuite's graspable assets to include (ids become rs_<name>).
        items: {type: string, enum: [bottle, can, cereal, lemon, milk, bread]}
        uniqueItems: true
        default: [bottle, can, cereal, lemon, milk, bread]
      procedural:
        type: object
        description: Procedurally generated instances, deterministic from the seed (ids <category>_<k>).
        additionalProperties: false
        default: {}
        properties:
          seed: {type: integer, minimum: 0, default: 0, description: Seed of every generated shape and texture.}
          categories:
            type: array
            description: Categories to generate.
            items: {type: string, enum: [bottle, can, box, jar, cup, fruit]}
            uniqueItems: true
            default: [bottle, can, box, jar, cup, fruit]
          per_category: {type: integer, minimum: 0, maximum: 1000, default: 4, description: Instances per category.}
          ood_per_category:
            type: integer
            minimum: 0
            maximum: 1000
            default: 1
            description: Of those, how many are held out (split ood, other shape families and palettes).
      meshes:
        type: object
        description: >-
          Your own target meshes by id (any format trimesh reads: OBJ, GLB, PLY, STL, ...), e.g. from an
          image-to-3D model; each is canonicalised, drop-tested and added to the library like the others.
        default: {}
        propertyNames: {pattern: "^[A-Za-z0-9_-]+$"}
        additionalProperties:
          type: object
          additionalProperties: false
          required: [file, category]
          properties:
            file: {type: string, minLength: 1, description: Mesh file (relative to the working directory).}
            category: {type: string, pattern: "^[A-Za-z0-9_-]+$", description: Object category (pairs it with source episodes).}
            split: {type: string, enum: [id, ood], default: ood, description: Evaluation split.}
            scale: {type: number, exclusiveMinimum: 0, maximum: 1000, default: 1.0, description: Metres per mesh unit.}
            color: {type: array, items: {type: integer, minimum: 0, maximum: 255}, minItems: 3, maxItems: 3, default: [180, 180, 180], description: RGB of an untextured mesh.}
      max_faces:
        type: integer
        minimum: 4
        maximum: 10000000
        default: 200000
        description: A mesh with more faces is refused (decimate it first; rendering and collision cost grow with it).
      density_kg_m3:
        type: number
        exclusiveMinimum: 0
        maximum: 5000
        default: 400
        description: Density applied to the convex hull to get an object's mass.
      mass_range_kg:
        type: array
        description: Masses are clipped into this range [min, max] (kg).
        items: {type: number, exclusiveMinimum: 0, maximum: 5}
        minItems: 2
        maxItems: 2
        default: [0.05, 0.5]
      friction:
        type: array
        description: MuJoCo friction of the object (sliding, torsional, rolling).
        items: {type: number, minimum: 0, maximum: 10}
        minItems: 3
        maxItems: 3
        default: [1.2, 0.01, 0.002]
  scene:
    type: object
    description: The Counter-to-Cabinet scene and its scripted expert.
    additionalProperties: false
    default: {}
    properties:
      fps: {type: integer, minimum: 1, maximum: 500, default: 20, description: Control frequency (Hz); one frame per step.}
      horizon: {type: integer, minimum: 10, maximum: 100000, default: 600, description: Most steps of one attempt.}
      max_attempts:
        type: integer
        minimum: 1
        maximum: 1000
        default: 5
        description: Attempts (fresh placements) per episode before the job fails; failures are logged.
      expert_noise:
        type: number
        minimum: 0
        maximum: 1
        default: 0
        description: >-
          Standard deviation of the temporally correlated noise added to the expert's position commands while it
          records (OSC_POSE units: 1 = 5 cm per step), as DART does: the executed command is the episode's action,
          the expert's own command its expert_action, which the datasets train on. 0 records the expert as it is.
      geometry:
        type: object
        description: >-
          Geometry of the Counter-to-Cabinet scene (pose6daug.core.settings.SceneParams; metres, radians).
        additionalProperties: false
        default: {}
        properties:
          counter_size: {type: array, items: {type: number, exclusiveMinimum: 0, maximum: 10}, minItems: 3, maxItems: 3, default: [0.8, 1.2, 0.05], description: "Counter extent x, y, z (m)."}
          counter_height: {type: number, minimum: 0.1, maximum: 3, default: 0.8, description: Height of the counter top (m).}
          region_x: {type: array, items: {type: number, minimum: -5, maximum: 5}, minItems: 2, maxItems: 2, default: [-0.24, -0.12], description: "Object placement region, world x [low, high] (m)."}
          region_y: {type: array, items: {type: number, minimum: -5, maximum: 5}, minItems: 2, maxItems: 2, default: [-0.26, -0.08], description: "Object placement region, world y [low, high] (m)."}
          yaw_range: {type: array, items: {type: number, minimum: -6.3, maximum: 6.3}, minItems: 2, maxItems: 2, default: [-3.141592653589793, 3.141592653589793], description: "Object yaw at placement [low, high] (rad)."}
          cabinet_open_x: {type: number, minimum: -5, maximum: 5, default: -0.12, description: World x of the cabinet's open front (m).}
          cabinet_y: {type: number, minimum: -5, maximum: 5, default: 0.22, description: World y of the cabinet's centre (m).}
          cabinet_inner: {type: array, items: {type: number, exclusiveMinimum: 0, maximum: 5}, minItems: 3, maxItems: 3, default: [0.22, 0.30, 0.60], description: "Cabinet interior depth (x), width (y), height (z) (m)."}
          cabinet_wall: {type: number, exclusiveMinimum: 0, maximum: 0.2, default: 0.015, description: Cabinet wall thickness (m).}
          success_tolerance_m: {type: number, minimum: 0, maximum: 0.2, default: 0.01, description: "Success: how far the object's box may stick out of the interior (m)."}
          gripper_far_m: {type: number, minimum: 0, maximum: 1, default: 0.12, description: "Success: the gripper at least this far from the object (m)."}
          gripper_open_m: {type: number, minimum: 0, maximum: 0.1, default: 0.05, description: Finger opening above which the gripper counts as open (m).}
          camera_fovy_deg: {type: number, exclusiveMinimum: 0, maximum: 170, default: 50.0, description: Vertical field of view of the fixed cameras (degrees).}
          cameras:
            type: object
            description: Fixed cameras by name, each looking from pos at lookat (world, m); the wrist camera is the robot's.
            propertyNames: {pattern: "^[A-Za-z0-9_-]+$"}
            additionalProperties:
              type: object
              additionalProperties: false
              required: [pos, lookat]
              properties:
                pos: {type: array, items: {type: number}, minItems: 3, maxItems: 3, description: Camera position (m).}
                lookat: {type: array, items: {type: number}, minItems: 3, maxItems: 3, description: Point it looks at (m).}
            default:
              left: {pos: [-0.70, 0.62, 1.45], lookat: [-0.12, 0.04, 0.88]}
              right: {pos: [-0.70, -0.62, 1.45], lookat: [-0.12, -0.04, 0.88]}
          robot_visual: {type: string, enum: [full, lowpoly], default: full, description: "The robot's visual meshes: robosuite's (full, ~168k faces) or decimated to robot_visual_faces (lowpoly; collision meshes and physics unchanged; cached in ~/.cache/pose6daug/robot_meshes or $POSE6DAUG_MESH_CACHE)."}
          robot_visual_faces: {type: integer, minimum: 1000, maximum: 200000, default: 20000, description: "Faces of all the robot's visual meshes together when robot_visual is lowpoly."}
  render:
    type: object
    description: Rendering of recorded episodes.
    additionalProperties: false
    default: {}
    properties:
      width: {type: integer, minimum: 16, maximum: 2048, default: 128, description: Image width (pixels).}
      height: {type: integer, minimum: 16, maximum: 2048, default: 128, description: Image height (pixels).}
      cameras:
        type: array
        description: Cameras recorded, in this order.
        items: {type: string, enum: [left, right, wrist]}
        minItems: 1
        uniqueItems: true
        default: [left, right, wrist]
      shadows: {type: boolean, default: true, description: Shadow maps (about 2x the cost on a software renderer).}
      reflections: {type: boolean, default: false, description: Mirror reflections of reflective materials.}
  plates:
    type: object
    description: Background plates (rule plates).
    additionalProperties: false
    default: {}
    properties:
      dilate_px:
        type: integer
        minimum: 0
        maximum: 50
        default: 3
        description: Dilation of the object mask before erasing (pixels).
      reprojection_frames:
        type: integer
        minimum: 1
        maximum: 100
        default: 4
        description: Frames per view used as reprojection sources for a frame (besides the same frame of the other views).
      model_render:
        type: boolean
        default: true
        description: >-
          With the episode's model (the project's scene, an import's own): the robot rendered at the recorded state
          where the source object hid it, and the source's shadow divided out where the model's lights cast one;
          the model is written to the plates folder (model.xml) for the MuJoCo renderer of the swap.
  swap:
    type: object
    description: >-
      The 3D object swap (rule augment: one job per episode, target and seed; or rule augment_batch: per_job
      augmented episodes of one source episode per job).
    additionalProperties: false
    default: {}
    properties:
      per_job:
        type: integer
        minimum: 1
        maximum: 1000000
        default: 1
        description: >-
          Augmented episodes (swap.targets x swap.seeds of one source episode, in that order) per job. 1 = one job
          each (small runs); more = batch jobs writing the same folders plus a manifest,
          results/augmented/{ep}/batch_{k}.json (large runs: a million augmented episodes plan in seconds). Any
          single results/augmented/{ep}/{target}/{seed} stays a valid target either way.
      targets:
        type: array
        description: Target object ids (from the library); every episode of swap.episodes is swapped to each.
        items: {type: string, pattern: "^[A-Za-z0-9_-]+$"}
        uniqueItems: true
        default: []
      episodes:
        type: array
        description: >-
          Source episodes that swap.targets apply to, and the baselines' methods with them (empty = every episode);
          the failure-driven pairs choose their own.
        items: {type: string, pattern: "^[A-Za-z0-9_-]+$"}
        uniqueItems: true
        default: []
      seeds:
        type: array
        description: Perturbation seeds per (episode, target).
        items: {type: integer, minimum: 0}
        uniqueItems: true
        default: [0]
      pose_source: {type: string, enum: [kinematic, sim], default: kinematic, description: Which trajectory drives the swap.}
      rotation_deg:
        type: number
        minimum: 0
        maximum: 180
        default: 180
        description: "Yaw drawn in [-x, x] degrees."
      flip_prob: {type: number, minimum: 0, maximum: 1, default: 0.0, description: Probability of turning the target upside down.}
      shift_m:
        type: number
        minimum: 0
        maximum: 0.1
        default: 0.02
        description: "Shift along the horizontal approach axis, drawn in [-x, x] m."
      perturbation:
        enum: [feasible, uniform]
        default: feasible
        description: >-
          feasible: the yaw, flip and shift drawn among the poses that pass the grasp checks for the pair (a grid
          of candidate cells, screened, the drawn pose checked in full; pose6daug.swap.feasible); uniform: drawn
          over the ranges, and rejected when the checks fail.
      pose_grid:
        type: array
        items: {type: integer, minimum: 1}
        minItems: 2
        maxItems: 2
        default: [24, 5]
        description: "feasible: the candidate cells, [yaw cells over the rotation range, shift cells over the shift range]."
      rescale: {type: boolean, default: true, description: Rescale the target to the grasp (vertical band, finger gap).}
      renderer:
        enum: [mujoco, raycast, simulator]
        default: mujoco
        description: >-
          mujoco: the target drawn by MuJoCo in the episode's model (its lights and cameras, the target's shadow
          where a light casts one; an episode without a model falls back to raycast); raycast: open3d's CPU ray
          caster with the model's recorded light; simulator: the whole scene re-rendered by MuJoCo with the
          target at the swap's pose (the ablation's appearance ceiling, for episodes with a model; not a method for
          recorded video).
      shadows:
        type: boolean
        default: true
        description: "mujoco: the target's shadow drawn into the plate where the model's lights cast shadows."
      rescale_mode:
        enum: [fit, paper]
        default: paper
        description: >-
          paper (the default, the paper's protocol): scaled up vertically only when it is too short for the grasp,
          otherwise its true size, and rejected when wider than the gap (the closed fingers would be inside it).
          fit: the target's height into grasp_band_m above the fingertips and its width across the fingers to the
          gap they closed to, both ways (within the scale bounds): the policy then never sees the target at its
          true size.
      grasp_band_m:
        type: array
        description: The target's top must end this far above the fingertips [min, max] (m).
        items: {type: number, minimum: 0, maximum: 0.2}
        minItems: 2
        maxItems: 2
        default: [0.015, 0.04]
      vertical_scale_bounds:
        type: array
        description: Allowed vertical scale [min, max]; outside it the swap is rejected.
        items: {type: number, exclusiveMinimum: 0, maximum: 10}
        minItems: 2
        maxItems: 2
        default: [0.5, 2.0]
      width_tolerance_m: {type: number, minimum: 0, maximum: 0.05, default: 0.004, description: Width mismatch accepted without rescaling (m).}
      width_scale_bounds:
        type: array
        description: Allowed horizontal scale [min, max]; outside it the swap is rejected.
        items: {type: number, exclusiveMinimum: 0, maximum: 10}
        minItems: 2
        maxItems: 2
        default: [0.7, 1.3]
      max_penetration_m: {type: number, minimum: 0, maximum: 0.05, default: 0.004, description: Finger-pad penetration beyond the source's that rejects a swap (m).}
      max_hand_penetration_m:
        type: number
        minimum: 0
        maximum: 0.05
        default: 0.005
        description: >-
          The gripper's hand (palm) inside the target beyond its depth inside the source that rejects a swap (m): a
          target too tall for a grasp from above reaches into the hand.
      max_pose_error_mm:
        type: number
        minimum: 0
        default: 20.0
        description: >-
          QC bound: the largest error (mm) of the kinematic pose trajectory against the recorded one, beyond which
          on_pose_error applies (an object let go onto another object, a wrong object body).
      on_pose_error:
        enum: [sim, reject]
        default: sim
        description: >-
          A kinematic pose beyond max_pose_error_mm: follow the recorded (simulated) pose instead (sim), or reject
          the swap with the reason (reject).
      max_pad_gap_m:
        type: number
        minimum: 0
        maximum: 0.05
        default: 0.006
        description: >-
          QC bound: the largest distance (m) of either finger pad from the target's surface at grasp onset (a pad
          far from the object holds nothing: a wrong object body, a target too narrow for the grasp).
      fingers:
        enum: [retarget, recorded]
        default: retarget
        description: >-
          retarget: the fingers close on the target at its own width, within the widest they open in the recording,
          where the episode has a model and states to re-draw its robot in (the project's scene, an imported HDF5
          demo with the Panda gripper): the arm keeps its recorded states, the actions are unchanged, and
          observation.state's gripper opening and the finger joints follow the new fingers (docs/swap.md).
          recorded: the recording's closure, and a target wider than it is rejected (a rig's folder always has
          it).
      max_finger_gap_m:
        type: number
        minimum: 0
        maximum: 0.05
        default: 0.001
        description: >-
          QC bound for retargeted fingers: how much farther (m) either pad may be from the target's surface than the
          recorded pad was from the source's, at any of 24 frames over the grasp (a concave target whose hull the
          pads touch but whose surface they do not).
      max_target_lost_to_plate:
        type: number
        minimum: 0
        maximum: 1
        default: 0.01
        description: >-
          QC bound: the largest share of the target's interior pixels, in any view and frame, that the plate's
          filled hole may hide (a filled hole is what lies behind the source object; hiding the target means its
          depth is wrong), counted in the core of the source's pixels (its boundary left out).
      min_lost_to_plate_px:
        type: integer
        minimum: 0
        default: 4
        description: >-
          QC bound, with max_target_lost_to_plate: a loss is a rejection only past this many pixels too (a share
          of an object 20 pixels across is a pixel or two of its boundary).
      min_label_iou:
        type: number
        minimum: 0
        maximum: 1
        default: 0.5
        description: >-
          QC bound: the least agreement, in any view and frame, of the source object's labels with its mesh
          projected at its recorded pose (plates.json: labels, min_agreement: the Dice overlap within one pixel,
          the robot's pixels left out); labels that miss the object leave it in the plate.
      max_moving_scene_px:
        type: integer
        minimum: 0
        default: 50
        description: >-
          QC bound: pixels of a static view labelled background or fixture whose depth changes over the episode
          (plates.json: scene_motion); past it, something that moves (the robot) is labelled as scene.
      physics_check:
        type: boolean
        default: true
        description: >-
          QC: replay the recorded actions open loop in physics with the target in the source's place, and reject
          the swap when it does not end in the cabinet (episodes of the project's scene whose source succeeded;
          imported episodes have no physics of the project's to replay in). About 9 CPU s per swap.
      preview: {type: boolean, default: true, description: "Write preview.mp4 of each augmented episode (original and augmented views side by side; about 0.3 CPU s each)."}
  baselines:
    type: object
    description: >-
      Baselines run on the same (episode, target) pairs as the swap and write the same episode layout
      (results/baselines/{method}/...).
    additionalProperties: false
    default: {}
    properties:
      methods:
        type: array
        description: Which baselines to run.
        items:
          type: string
          enum: [mimicgen, edit2d, swap_raycast_fit, swap_raycast_paper, swap_simulator_paper, swap_fingers_recorded]
        uniqueItems: true
        default: [mimicgen, edit2d]
      mimicgen:
        type: object
        description: >-
          MimicGen-style generation (rule mimicgen, one job per episode, target and attempt); perturbation ranges
          come from section swap.
        additionalProperties: false
        default: {}
        properties:
          attempts:
            type: integer
            minimum: 1
            maximum: 10000
            default: 32
            description: Attempts (fresh seeds) per (episode, target); the paper uses 32.
          max_step_m: {type: number, exclusiveMinimum: 0, maximum: 1, default: 0.03, description: "Longest move per control step when interpolating between segments (m; the source expert's speed limit)."}
          max_rot_rad: {type: number, exclusiveMinimum: 0, maximum: 3.2, default: 0.15, description: "Largest turn per control step when interpolating (rad)."}
          interpolation_steps:
            type: integer
            minimum: 0
            maximum: 200
            default: 5
            description: Fewest interpolation steps between subtask segments (more when the move is long).
          action_noise:
            type: number
            minimum: 0
            maximum: 1
            default: 0.05
            description: Gaussian noise added to the normalised pose actions (MimicGen's default 0.05).
          settle_steps: {type: integer, minimum: 0, maximum: 1000, default: 10, description: Steps after the last segment before success is checked.}
  quality:
    type: object
    description: Quality metrics of every augmented episode (rules quality, quality_report).
    additionalProperties: false
    default: {}
    properties:
      frame_stride:
        type: integer
        minimum: 1
        maximum: 1000
        default: 4
        description: Evaluate every n-th frame (1 = all; the simulator re-render is the cost).
      min_mask_px:
        type: integer
        minimum: 1
        maximum: 100000
        default: 10
        description: Fewest mask pixels for a centroid in the cross-view measure.
      physics_replay: {type: boolean, default: true, description: Replay the source actions with the target in physics.}
      enabled: {type: boolean, default: true, description: Measure quality (off for large generation runs).}
      hard_seeds:
        type: integer
        minimum: 0
        default: 0
        description: >-
          Also measure the failure-driven pairs: the first this many seeds (attempts, for MimicGen-style) of every
          hard pair and enabled method (0 = none); the table then has a row per method and renderer.
  datasets:
    type: object
    description: >-
      LeRobot datasets (rule dataset) by name; each lists its sources: original (the source episodes), the
      augmented episodes of a method for swap.targets (pose6daug, mimicgen, edit2d), and those of a method for the
      failure-driven pairs (hard_pose6daug, hard_mimicgen, hard_edit2d; see failure_driven). Only valid episodes
      go in.
    propertyNames: {pattern: "^[A-Za-z0-9_-]+$"}
    default:
      original: [original]
      swap: [original, pose6daug]
      mimicgen: [original, mimicgen]
      edit2d: [original, edit2d]
      swap_only: [pose6daug]
    additionalProperties:
      type: array
      items:
        type: string
        enum: [original, pose6daug, mimicgen, edit2d, swap_raycast_fit, swap_raycast_paper, swap_simulator_paper,
               swap_fingers_recorded, hard_pose6daug, hard_mimicgen, hard_edit2d, hard_swap_raycast_fit,
               hard_swap_raycast_paper, hard_swap_simulator_paper, hard_swap_fingers_recorded]
      minItems: 1
      uniqueItems: true
  dataset_parts:
    type: object
    description: >-
      The encoding of the datasets' sources (rule dataset_part, results/dataset_parts/{source}/{k}): each source's
      episodes are cut into parts, encoded once for every dataset that lists the source and in parallel, each as
      soon as its episodes exist, then assembled without re-encoding (rule dataset).
    additionalProperties: false
    default: {}
    properties:
      per_job:
        type: integer
        minimum: 0
        maximum: 1000000
        default: 8
        description: >-
          Episodes per part (a batch manifest of swap.per_job counts as one); 0 = one part per source. Each job
          pays about 5 s of imports, so a part of a few episodes costs little and lets the encoding of the source
          episodes overlap their rendering.
  failure_driven:
    type: object
    description: >-
      Failure-driven target choice (checkpoint hard_objects, results/hard/targets.json): evaluation.base_policy is
      rolled out over the evaluation objects; an object is hard when its success is at most
      evaluation.hard_threshold (or, with include_unseen, when the policy's training data never showed it); each
      hard object is paired with the source episodes of its category. Datasets use the pairs through the sources
      hard_pose6daug, hard_mimicgen and hard_edit2d.
    additionalProperties: false
    default: {}
    properties:
      include_unseen: {type: boolean, default: true, description: Objects never seen in training are hard too.}
      pairing:
        type: string
        enum: [category, any]
        default: category
        description: >-
          category: source episodes of the hard object's category (every episode when none has it, noted in
          targets.json); any: every source episode.
      per_object: {type: integer, minimum: 0, default: 0, description: Source episodes per hard object (0 = all).}
      selection_seeds:
        type: array
        items: {type: integer, minimum: 0}
        uniqueItems: true
        default: []
        description: >-
          Rollout seeds of the selection rollouts that choose the hard objects (and Table 1's failure objects, those
          the base policy never solved there), at placements disjoint from the evaluation's (evaluation.seeds, which
          must not share a seed with them); empty = the evaluation rollouts choose (selection and evaluation on the
          same rollouts).
      expert_policy:
        type: string
        default: ""
        description: >-
          A policy of kind expert rolled out on the pool at the selection seeds: an object it never succeeds on
          cannot be done in this scene (reported as such in targets.json) and is not a target; empty = no check.
      seeds:
        type: array
        items: {type: integer, minimum: 0}
        uniqueItems: true
        minItems: 1
        default: [0]
        description: >-
          Augmentation seeds per pair (MimicGen-style makes baselines.mimicgen.attempts attempts); with
          episodes_per_object, leave it at its default.
      episodes_per_object:
        type: integer
        minimum: 0
        default: 0
        description: >-
          Augmented episodes per hard object, spread over its pairs (every fitting source episode, up to
          per_object): each of its n pairs gets seeds 0 .. ceil(N / n) - 1, so a hard object that fits one source
          takes all N from it and one that fits four takes N / 4 from each. 0: every pair gets failure_driven.seeds.
          baselines.mimicgen.attempts then count per hard object too, spread the same way.
  training:
    type: object
    description: Policies trained on the datasets (rule train), one job per named policy and seed.
    additionalProperties: false
    default: {}
    properties:
      policy:
        type: string
        pattern: "^(gr00t_flow|lerobot:[a-z0-9_]+)$"
        default: gr00t_flow
        description: >-
          The policy type of the trained policies (pose6daug.learn.policies): gr00t_flow (a small GR00T-style
          flow-matching policy, pose6daug.learn.policies.gr00t_flow, CPU) or lerobot:<type> (lerobot's own policy
          through lerobot-train; lerobot:groot is GR00T N1.5, which needs a GPU and its weights).
      params:
        type: object
        description: >-
          The gr00t_flow policy (pose6daug.learn.policies.gr00t_flow.configuration_gr00t_flow.Gr00tFlowConfig); state
          and action sizes come from the dataset, the seed from training.seeds and the threads from the rule.
        additionalProperties: false
        default: {}
        properties:
          cameras: {type: array, items: {type: string, pattern: "^[A-Za-z0-9_-]+$"}, minItems: 1, uniqueItems: true, default: [left, right, wrist], description: Views the policy sees.}
          action_space: {enum: [absolute, delta], default: absolute, description: "What the policy predicts: absolute (the dataset's action, end-effector pose targets, converted to the env's OSC_POSE deltas against the pose at each executed step) or delta (the dataset's env_action, the env's own action)."}
          image_size: {type: integer, minimum: 16, maximum: 512, default: 64, description: "Images are resized to this square size (pixels; a multiple of 16)."}
          crop:
            type: object
            default: {}
            description: >-
              camera -> [x0, y0, x1, y1], fractions of the frame: the part of that view the policy sees (cropped before
              the resize, in training and rollouts alike); views not listed are seen whole.
            additionalProperties: {type: array, items: {type: number, minimum: 0, maximum: 1}, minItems: 4, maxItems: 4}
          d_model: {type: integer, minimum: 8, maximum: 4096, default: 128, description: Transformer width (a multiple of n_heads).}
          n_heads: {type: integer, minimum: 1, maximum: 64, default: 4, description: Attention heads.}
          n_layers: {type: integer, minimum: 1, maximum: 48, default: 2, description: Transformer layers of the action head.}
          chunk: {type: integer, minimum: 1, maximum: 256, default: 16, description: Actions predicted per chunk.}
          flow_steps: {type: integer, minimum: 1, maximum: 1000, default: 10, description: Euler steps when sampling an action chunk.}
          n_tasks: {type: integer, minimum: 1, maximum: 100000, default: 8, description: Size of the task-token table.}
          steps: {type: integer, minimum: 1, maximum: 10000000, default: 1000, description: Optimisation steps.}
          batch_size: {type: integer, minimum: 1, maximum: 65536, default: 32, description: Batch size.}
          lr: {type: number, exclusiveMinimum: 0, maximum: 1, default: 0.0003, description: Peak learning rate (AdamW).}
          weight_decay: {type: number, minimum: 0, maximum: 1, default: 0.0001, description: AdamW weight decay.}
          warmup_steps: {type: integer, minimum: 0, maximum: 1000000, default: 50, description: Linear warm-up steps before the cosine decay.}
          shift_px: {type: integer, minimum: 0, maximum: 64, default: 4, description: "Random-shift image augmentation (pixels at image_size; 0 = off)."}
      lerobot_args:
        type: object
        default: {}
        description: >-
          For policy lerobot:<type>: lerobot-train options without the leading dashes (e.g. policy.chunk_size: 20,
          steps: 1000), passed as --key=value.
        propertyNames: {pattern: "^[A-Za-z0-9_.]+$"}
        additionalProperties: {type: [string, number, boolean, "null"]}
      seeds:
        type: array
        items: {type: integer, minimum: 0}
        uniqueItems: true
        minItems: 1
        default: [0]
        description: Training seeds (the paper reports mean and spread over 3).
      policies:
        type: object
        default: {}
        description: Named policies; each trains on a dataset, from scratch or from another policy (init).
        propertyNames: {pattern: "^[A-Za-z0-9_-]+$"}
        additionalProperties:
          type: object
          additionalProperties: false
          properties:
            kind:
              enum: [trained, expert]
              default: trained
              description: >-
                trained (on a dataset, with training.policy) or expert (the scripted expert behind the rollout
                interface, no training and no dataset: the oracle that checks the evaluation path).
            dataset: {type: string, pattern: "^[A-Za-z0-9_-]+$", description: A dataset name from section datasets.}
            init: {type: string, pattern: "^[A-Za-z0-9_-]+$", description: Continue from this policy (same seed).}
            params:
              type: object
              default: {}
              description: >-
                training.params keys overridden for this policy (gr00t_flow; e.g. fewer steps to fine-tune); the
                architecture keys must match its init policy's.
          if: {properties: {kind: {const: expert}}, required: [kind]}
          then: {not: {anyOf: [{required: [dataset]}, {required: [init]}]}}
          else: {required: [dataset]}
  evaluation:
    type: object
    description: Rollouts of every trained policy (rule rollout) and the success table (rule report).
    additionalProperties: false
    default: {}
    properties:
      base_policy: {type: string, pattern: "^[A-Za-z0-9_-]*$", default: "", description: The policy turnover and recovery are measured against (empty = none).}
      objects:
        type: array
        description: Object ids rolled out (empty = the episodes' objects and the swap targets).
        items: {type: string, pattern: "^[A-Za-z0-9_-]+$"}
        uniqueItems: true
        default: []
      ablation:
        type: object
        description: >-
          The ablation table (results/report/ablation.{csv,md}): each arm (a policy, with what it is) on the hard
          objects and the seen controls, against the control policy; empty arms = no table.
        additionalProperties: false
        default: {}
        properties:
          control: {type: string, default: "", description: The control arm (e.g. base_ft).}
          arms:
            type: object
            default: {}
            additionalProperties: {type: string}
            description: policy -> what the arm is, in table order.
      seen_controls:
        type: array
        description: >-
          With failure_driven.selection_seeds: evaluate every policy on the hard objects (chosen on the selection
          rollouts of evaluation.objects, the pool) and on these seen objects (what fine-tuning costs), instead of
          on the whole pool (Table 2's protocol); empty = on evaluation.objects.
        items: {type: string, pattern: "^[A-Za-z0-9_-]+$"}
        uniqueItems: true
        default: []
      seeds:
        type: array
        description: Rollout job seeds per (policy, object); each job runs params.n rollouts.
        items: {type: integer, minimum: 0}
        uniqueItems: true
        default: [0]
      hard_threshold: {type: number, minimum: 0, maximum: 1, default: 0.3, description: An object is hard when the base policy succeeds at most this often.}
      primary_comparisons:
        type: array
        default: []
        description: >-
          The comparisons declared before the run (policy a against policy b on a scope: failure, the base
          policy's failure episodes; hard, all hard objects; id, the objects of the id split); the report marks
          them primary and Holm-adjusts their McNemar p-values as one family (comparisons.csv: p_holm); every other
          comparison is exploratory.
        items:
          type: object
          additionalProperties: false
          required: [a, b, scope]
          properties:
            a: {type: string, pattern: "^[A-Za-z0-9_-]+$", description: A policy of training.policies.}
            b: {type: string, pattern: "^[A-Za-z0-9_-]+$", description: A policy of training.policies.}
            scope: {enum: [failure, failure_objects, hard, id], description: "failure episodes, failure objects (never solved in selection), all hard objects or the id split's objects."}
      params:
        type: object
        description: >-
          Rollouts (pose6daug.core.settings.RolloutParams); images are rendered as the episodes were (section
          render) unless width, height, shadows or reflections are set here, in the episodes' scene and at their fps.
        additionalProperties: false
        default: {}
        properties:
          n: {type: integer, minimum: 1, maximum: 100000, default: 2, description: Rollouts per job.}
          horizon: {type: integer, minimum: 1, maximum: 100000, default: 400, description: Most control steps of a rollout.}
          replan: {type: integer, minimum: 1, maximum: 256, default: 8, description: Actions executed per predicted chunk (at most training.params.chunk).}
          noise: {type: number, minimum: 0, maximum: 10, default: 0.0, description: "The gr00t_flow policy's initial-noise scale when it samples an action chunk: 1 draws from the learned distribution, 0 integrates the flow from the noise's centre (deterministic; measured better in closed loop, README 'Measured')."}
          videos: {type: integer, minimum: 0, maximum: 100000, default: 1, description: Rollouts of each job kept as video (at most n).}
          early_stop: {type: boolean, default: true, description: Stop a rollout once the object fell off the counter or was knocked over (the column stop says why each rollout ended).}
          width: {type: integer, minimum: 16, maximum: 2048, description: Image width (pixels; default render.width).}
          height: {type: integer, minimum: 16, maximum: 2048, description: Image height (pixels; default render.height).}
          shadows: {type: boolean, description: Shadows (default render.shadows).}
          reflections: {type: boolean, description: Reflections (default render.reflections).}
  episodes:
    type: object
    description: >-
      Source episodes by id, of three kinds: the scripted expert in the project's scene ({object, seed}); an episode
      folder in the contract made elsewhere ({path}, rule import_episode); a demo of a robosuite, robomimic or
      MimicGen HDF5 file ({hdf5, demo}, rule import_episode), or all or some of its demos ({hdf5, demos}: one episode
      <id>_<demo> per demo).
    default: {}
    propertyNames: {pattern: "^[A-Za-z0-9_-]+$"}
    additionalProperties:
      oneOf:  # one branch per source kind, its title the kind's name in pose6daug.sources.registry
        - title: expert
          type: object
          additionalProperties: false
          required: [object, seed]
          properties:
            object: {type: string, pattern: "^[A-Za-z0-9_-]+$", description: Object id from the library.}
            seed: {type: integer, minimum: 0, description: Scene seed (object placement).}
        - title: folder
          type: object
          additionalProperties: false
          required: [path]
          properties:
            path: {type: string, minLength: 1, description: An episode folder in the contract (relative to the working directory).}
            object_category: {type: string, pattern: "^[A-Za-z0-9_-]+$", description: "The object's category (default: meta.json's)."}
        - title: hdf5
          type: object
          additionalProperties: false
          required: [hdf5]
          oneOf: [{required: [demo]}, {required: [demos]}]
          properties:
            hdf5: {type: string, minLength: 1, description: The HDF5 file (relative to the working directory).}
            demo: {type: string, pattern: "^[A-Za-z0-9_-]+$", description: "The demo (data/<demo>)."}
            demos:
              description: "all: every demo of the file; or a list of demo names: one episode <id>_<demo> each."
              oneOf:
                - {const: all}
                - {type: array, minItems: 1, uniqueItems: true, items: {type: string, pattern: "^[A-Za-z0-9_-]+$"}}
            object_body: {type: string, minLength: 1, description: "The manipulated object's body (default: the free body that moves with the gripper)."}
            object_id: {type: string, pattern: "^[A-Za-z0-9_-]+$", description: "The object's id (default: its body's name)."}
            object_category: {type: string, pattern: "^[A-Za-z0-9_-]+$", description: "The object's category (default: unknown)."}
            task: {type: string, minLength: 1, description: "The task string (default: the environment's name)."}
            cameras:
              type: array
              minItems: 1
              description: "The cameras rendered, in order: the model's own, by name, or added ones (default: [agentview, robot0_eye_in_hand])."
              items:
                oneOf:
                  - {type: string, pattern: "^[A-Za-z0-9_-]+$"}
                  - type: object
                    additionalProperties: false
                    required: [name, pos, lookat]
                    properties:
                      name: {type: string, pattern: "^[A-Za-z0-9_-]+$"}
                      pos: {type: array, items: {type: number}, minItems: 3, maxItems: 3, description: "Camera position (world, m)."}
                      lookat: {type: array, items: {type: number}, minItems: 3, maxItems: 3, description: The point it looks at.}
                      fovy: {type: number, exclusiveMinimum: 0, maximum: 170, description: "Vertical field of view (degrees; default 45)."}

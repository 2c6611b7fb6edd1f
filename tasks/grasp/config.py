"""The grasp task's config: objects, tray, cameras, action scaling and the timing of the scripted grasp.

Heights are measured from the tray floor (where objects rest) except ``lift_threshold``, which is
measured from the table top as in the paper ("lifted 0.2 m higher than the table").
"""

from __future__ import annotations

from dataclasses import dataclass, field

from skillforge.env import TaskConfig


@dataclass(kw_only=True)
class GraspConfig(TaskConfig):
    max_steps: int = field(default=20, metadata={"help": "steps before the gripper closes wherever it is"})
    control_dt: float = field(default=0.1, metadata={"help": "seconds of simulation per env step"})
    # ---- objects --------------------------------------------------------------------------
    objects: str = field(default="random", metadata={
        "help": "object set: random, random_heldout, tools, tools_all, tools_train, tools_select or dir:PATH"})
    num_objects: int = field(default=5, metadata={"help": "objects from the set dropped into the tray"})
    distractors: int = field(default=0, metadata={
        "help": "extra objects from the 'random' set; lifting one does not count as success"})
    mesh_scale: float = field(default=1.0, metadata={"help": "dir: sets only: mesh file units to metres"})
    density: float = field(default=600.0, metadata={"help": "dir: sets only: kg/m^3 for files that give no mass"})
    object_set_seed: int = field(default=0, metadata={"help": "which procedural family the random sets are"})
    random_revision: int = field(default=1, metadata={
        "help": "the random family's revision: 1 as every result before it, 2 adds bladed objects (thin blades "
                "on compact bodies)"})
    pool_size: int = field(default=10, metadata={
        "help": "objects compiled into the model at once; each episode draws num_objects of them"})
    pool_episodes: int = field(default=5, metadata={
        "help": "episodes before a new pool is drawn from the set and compiled (1: every episode)"})
    # ---- tray and workspace ----------------------------------------------------------------
    tray_center: tuple[float, float] = field(default=(0.58, 0.0), metadata={"help": "tray centre (m, world xy)"})
    tray_size: tuple[float, float] = field(default=(0.40, 0.40), metadata={"help": "tray inner size (m)"})
    bin: bool = field(default=False, metadata={"help": "add a bin beside the tray (a place to put what was grasped)"})
    bin_pos: tuple[float, float] = field(default=(0.25, -0.45), metadata={
        "help": "bin centre on the table (m, world xy); outside the default camera's view"})
    start_height: float = field(default=0.30, metadata={"help": "TCP height above the tray floor at reset (m)"})
    start_spread: float = field(default=0.08, metadata={
        "help": "the TCP starts uniformly within this distance of the tray centre in x and y (m)"})
    start_yaw_range: float = field(default=0.0, metadata={
        "help": "the jaw's yaw at reset is uniform within this of 0 (rad); 0: always 0, as pybullet's Kuka in the "
                "paper's env (a student learns the turn far better, docs/RESULTS.md); 1.5708: anywhere"})
    # ---- actions -----------------------------------------------------------------------------
    auto_descend: bool = field(default=True, metadata={
        "help": "true: action (dx, dy, dyaw), fixed descent per step; false: (dx, dy, dz, dyaw, close)"})
    action_scale: float = field(default=0.05, metadata={"help": "metres of TCP motion per unit action"})
    yaw_scale: float = field(default=0.25, metadata={"help": "radians of gripper yaw per unit action"})
    descend_step: float = field(default=0.03, metadata={"help": "automatic descent per step (m)"})
    grasp_height: float = field(default=0.018, metadata={
        "help": "TCP height above the tray floor where the descent stops and the gripper closes (m)"})
    expert_grasp_slack: float = field(default=0.0, metadata={
        "help": "the expert takes the grasp nearest the jaw among those holding within this much of the best "
                "score (centre-of-mass offset over grip height); 0: always the best-holding grasp"})
    expert_wide_cost: float = field(default=0.0, metadata={
        "help": "added to a grasp's score per cm it is wider than 5 cm, so the expert prefers grasps that leave "
                "the jaw room to miss by a little; 0: width does not matter"})
    expert_soft_clip: bool = field(default=False, metadata={
        "help": "the expert's actions beyond [-1, 1] are compressed (logarithmically) instead of clipped: the env "
                "clips them, so the expert moves the same, but as DAgger labels they tell the student how far it "
                "still has to move and turn, at every step, not only which way"})
    # ---- the scripted close-and-lift ---------------------------------------------------------
    lift_to: float = field(default=0.32, metadata={"help": "TCP height above the table the lift ends at (m)"})
    lift_threshold: float = field(default=0.2, metadata={
        "help": "success: a target object's centre of mass ends this far above the table (m)"})
    settle_time: float = field(default=0.3, metadata={"help": "seconds the dropped objects settle at reset"})
    close_time: float = field(default=0.15, metadata={
        "help": "seconds the gripper squeezes before lifting, after its command has travelled to closed"})
    lift_time: float = field(default=0.35, metadata={"help": "seconds the lift takes (minimum-jerk profile)"})
    hold_time: float = field(default=0.15, metadata={"help": "seconds held at the top before success is judged"})
    max_slip: float = field(default=0.02, metadata={
        "help": "an object moving more than this relative to the TCP during the hold slipped (m)"})
    # ---- observation ------------------------------------------------------------------------
    image_size: int = field(default=48, metadata={"help": "camera image height and width (px)"})
    image_obs: bool = field(default=True, metadata={"help": "false: skip rendering, the image stays black"})
    cameras: int = field(default=1, metadata={"help": "views around the tray, stacked along the channels"})
    camera_azimuth: float = field(default=30.0, metadata={
        "help": "first camera's direction from the tray centre (deg, from world +x); others spread evenly"})
    camera_elevation: float = field(default=55.0, metadata={"help": "camera elevation above the tray (deg)"})
    camera_distance: float = field(default=0.85, metadata={"help": "camera distance from the tray centre (m)"})
    camera_fovy: float = field(default=42.0, metadata={"help": "vertical field of view (deg)"})
    camera_wrist: bool = field(default=False, metadata={
        "help": "also observe a view from the hand down between the fingers ('wrist_image', image_size square): "
                "it turns with the jaw, so an object's angle in it is the turn still needed, and it nears the "
                "object as the jaw descends (the paper's observation is the tray camera alone)"})
    camera_wrist_fovy: float = field(default=60.0, metadata={"help": "the wrist camera's vertical field of view (deg)"})
    camera_wrist_back: float = field(default=0.045, metadata={
        "help": "how far behind the tool centre point, along the approach axis, the wrist camera sits (m)"})
    first_frame: bool = field(default=False, metadata={
        "help": "also observe the episode's first image ('first_image'), taken at reset before the arm comes "
                "down between the camera and the object: a memory of the tray as it was"})
    randomize: bool = field(default=False, metadata={
        "help": "per episode: jitter camera poses, light and the colours of table, tray and objects"})
    camera_jitter: float = field(default=0.03, metadata={
        "help": "with randomize: camera position and look-at jitter, uniform per axis (m)"})

    @property
    def max_objects(self) -> int:
        """Rows of the privileged observation: targets plus distractors."""
        return self.num_objects + self.distractors

from google.protobuf.internal import containers as _containers
from google.protobuf.internal import enum_type_wrapper as _enum_type_wrapper
from google.protobuf import descriptor as _descriptor
from google.protobuf import message as _message
from collections.abc import Iterable as _Iterable, Mapping as _Mapping
from typing import ClassVar as _ClassVar, Optional as _Optional, Union as _Union

DESCRIPTOR: _descriptor.FileDescriptor

class Status(int, metaclass=_enum_type_wrapper.EnumTypeWrapper):
    __slots__ = ()
    STATUS_UNSPECIFIED: _ClassVar[Status]
    SUCCESSFUL: _ClassVar[Status]
    PENDING: _ClassVar[Status]
    FAILED: _ClassVar[Status]
STATUS_UNSPECIFIED: Status
SUCCESSFUL: Status
PENDING: Status
FAILED: Status

class Vec3(_message.Message):
    __slots__ = ("x", "y", "z")
    X_FIELD_NUMBER: _ClassVar[int]
    Y_FIELD_NUMBER: _ClassVar[int]
    Z_FIELD_NUMBER: _ClassVar[int]
    x: float
    y: float
    z: float
    def __init__(self, x: _Optional[float] = ..., y: _Optional[float] = ..., z: _Optional[float] = ...) -> None: ...

class Quaternion(_message.Message):
    __slots__ = ("x", "y", "z", "w")
    X_FIELD_NUMBER: _ClassVar[int]
    Y_FIELD_NUMBER: _ClassVar[int]
    Z_FIELD_NUMBER: _ClassVar[int]
    W_FIELD_NUMBER: _ClassVar[int]
    x: float
    y: float
    z: float
    w: float
    def __init__(self, x: _Optional[float] = ..., y: _Optional[float] = ..., z: _Optional[float] = ..., w: _Optional[float] = ...) -> None: ...

class Pose(_message.Message):
    __slots__ = ("position", "rotation")
    POSITION_FIELD_NUMBER: _ClassVar[int]
    ROTATION_FIELD_NUMBER: _ClassVar[int]
    position: Vec3
    rotation: Quaternion
    def __init__(self, position: _Optional[_Union[Vec3, _Mapping]] = ..., rotation: _Optional[_Union[Quaternion, _Mapping]] = ...) -> None: ...

class Box3D(_message.Message):
    __slots__ = ("center", "size")
    CENTER_FIELD_NUMBER: _ClassVar[int]
    SIZE_FIELD_NUMBER: _ClassVar[int]
    center: Vec3
    size: Vec3
    def __init__(self, center: _Optional[_Union[Vec3, _Mapping]] = ..., size: _Optional[_Union[Vec3, _Mapping]] = ...) -> None: ...

class Box2D(_message.Message):
    __slots__ = ("x_min", "y_min", "x_max", "y_max")
    X_MIN_FIELD_NUMBER: _ClassVar[int]
    Y_MIN_FIELD_NUMBER: _ClassVar[int]
    X_MAX_FIELD_NUMBER: _ClassVar[int]
    Y_MAX_FIELD_NUMBER: _ClassVar[int]
    x_min: float
    y_min: float
    x_max: float
    y_max: float
    def __init__(self, x_min: _Optional[float] = ..., y_min: _Optional[float] = ..., x_max: _Optional[float] = ..., y_max: _Optional[float] = ...) -> None: ...

class PointCloud(_message.Message):
    __slots__ = ("xyz",)
    XYZ_FIELD_NUMBER: _ClassVar[int]
    xyz: bytes
    def __init__(self, xyz: _Optional[bytes] = ...) -> None: ...

class Detection(_message.Message):
    __slots__ = ("object_id", "score", "box_3d", "box_2d")
    OBJECT_ID_FIELD_NUMBER: _ClassVar[int]
    SCORE_FIELD_NUMBER: _ClassVar[int]
    BOX_3D_FIELD_NUMBER: _ClassVar[int]
    BOX_2D_FIELD_NUMBER: _ClassVar[int]
    object_id: str
    score: float
    box_3d: Box3D
    box_2d: Box2D
    def __init__(self, object_id: _Optional[str] = ..., score: _Optional[float] = ..., box_3d: _Optional[_Union[Box3D, _Mapping]] = ..., box_2d: _Optional[_Union[Box2D, _Mapping]] = ...) -> None: ...

class CreateAgentRequest(_message.Message):
    __slots__ = ("robot_id", "config")
    ROBOT_ID_FIELD_NUMBER: _ClassVar[int]
    CONFIG_FIELD_NUMBER: _ClassVar[int]
    robot_id: str
    config: bytes
    def __init__(self, robot_id: _Optional[str] = ..., config: _Optional[bytes] = ...) -> None: ...

class CameraModel(_message.Message):
    __slots__ = ("fov_deg", "aspect", "near", "far")
    FOV_DEG_FIELD_NUMBER: _ClassVar[int]
    ASPECT_FIELD_NUMBER: _ClassVar[int]
    NEAR_FIELD_NUMBER: _ClassVar[int]
    FAR_FIELD_NUMBER: _ClassVar[int]
    fov_deg: float
    aspect: float
    near: float
    far: float
    def __init__(self, fov_deg: _Optional[float] = ..., aspect: _Optional[float] = ..., near: _Optional[float] = ..., far: _Optional[float] = ...) -> None: ...

class CreateAgentReply(_message.Message):
    __slots__ = ("status", "message", "robot_id", "camera", "camera_default")
    STATUS_FIELD_NUMBER: _ClassVar[int]
    MESSAGE_FIELD_NUMBER: _ClassVar[int]
    ROBOT_ID_FIELD_NUMBER: _ClassVar[int]
    CAMERA_FIELD_NUMBER: _ClassVar[int]
    CAMERA_DEFAULT_FIELD_NUMBER: _ClassVar[int]
    status: Status
    message: str
    robot_id: str
    camera: CameraModel
    camera_default: bool
    def __init__(self, status: _Optional[_Union[Status, str]] = ..., message: _Optional[str] = ..., robot_id: _Optional[str] = ..., camera: _Optional[_Union[CameraModel, _Mapping]] = ..., camera_default: _Optional[bool] = ...) -> None: ...

class GetAgentCreationStatusRequest(_message.Message):
    __slots__ = ("robot_id",)
    ROBOT_ID_FIELD_NUMBER: _ClassVar[int]
    robot_id: str
    def __init__(self, robot_id: _Optional[str] = ...) -> None: ...

class GetAgentCreationStatusReply(_message.Message):
    __slots__ = ("status", "message", "robot_id")
    STATUS_FIELD_NUMBER: _ClassVar[int]
    MESSAGE_FIELD_NUMBER: _ClassVar[int]
    ROBOT_ID_FIELD_NUMBER: _ClassVar[int]
    status: Status
    message: str
    robot_id: str
    def __init__(self, status: _Optional[_Union[Status, str]] = ..., message: _Optional[str] = ..., robot_id: _Optional[str] = ...) -> None: ...

class UpdateSearchRegionRequest(_message.Message):
    __slots__ = ("robot_id", "camera_pose", "point_cloud", "region_box", "action_id")
    ROBOT_ID_FIELD_NUMBER: _ClassVar[int]
    CAMERA_POSE_FIELD_NUMBER: _ClassVar[int]
    POINT_CLOUD_FIELD_NUMBER: _ClassVar[int]
    REGION_BOX_FIELD_NUMBER: _ClassVar[int]
    ACTION_ID_FIELD_NUMBER: _ClassVar[int]
    robot_id: str
    camera_pose: Pose
    point_cloud: PointCloud
    region_box: Box3D
    action_id: str
    def __init__(self, robot_id: _Optional[str] = ..., camera_pose: _Optional[_Union[Pose, _Mapping]] = ..., point_cloud: _Optional[_Union[PointCloud, _Mapping]] = ..., region_box: _Optional[_Union[Box3D, _Mapping]] = ..., action_id: _Optional[str] = ...) -> None: ...

class UpdateSearchRegionReply(_message.Message):
    __slots__ = ("status", "message", "robot_id", "num_points", "points_dropped", "area")
    STATUS_FIELD_NUMBER: _ClassVar[int]
    MESSAGE_FIELD_NUMBER: _ClassVar[int]
    ROBOT_ID_FIELD_NUMBER: _ClassVar[int]
    NUM_POINTS_FIELD_NUMBER: _ClassVar[int]
    POINTS_DROPPED_FIELD_NUMBER: _ClassVar[int]
    AREA_FIELD_NUMBER: _ClassVar[int]
    status: Status
    message: str
    robot_id: str
    num_points: int
    points_dropped: int
    area: Box3D
    def __init__(self, status: _Optional[_Union[Status, str]] = ..., message: _Optional[str] = ..., robot_id: _Optional[str] = ..., num_points: _Optional[int] = ..., points_dropped: _Optional[int] = ..., area: _Optional[_Union[Box3D, _Mapping]] = ...) -> None: ...

class ProcessObservationRequest(_message.Message):
    __slots__ = ("robot_id", "camera_pose", "detections", "point_cloud", "action_id", "action_finished", "elapsed_s")
    ROBOT_ID_FIELD_NUMBER: _ClassVar[int]
    CAMERA_POSE_FIELD_NUMBER: _ClassVar[int]
    DETECTIONS_FIELD_NUMBER: _ClassVar[int]
    POINT_CLOUD_FIELD_NUMBER: _ClassVar[int]
    ACTION_ID_FIELD_NUMBER: _ClassVar[int]
    ACTION_FINISHED_FIELD_NUMBER: _ClassVar[int]
    ELAPSED_S_FIELD_NUMBER: _ClassVar[int]
    robot_id: str
    camera_pose: Pose
    detections: _containers.RepeatedCompositeFieldContainer[Detection]
    point_cloud: PointCloud
    action_id: str
    action_finished: bool
    elapsed_s: float
    def __init__(self, robot_id: _Optional[str] = ..., camera_pose: _Optional[_Union[Pose, _Mapping]] = ..., detections: _Optional[_Iterable[_Union[Detection, _Mapping]]] = ..., point_cloud: _Optional[_Union[PointCloud, _Mapping]] = ..., action_id: _Optional[str] = ..., action_finished: _Optional[bool] = ..., elapsed_s: _Optional[float] = ...) -> None: ...

class IgnoredDetection(_message.Message):
    __slots__ = ("object_id", "reason")
    OBJECT_ID_FIELD_NUMBER: _ClassVar[int]
    REASON_FIELD_NUMBER: _ClassVar[int]
    object_id: str
    reason: str
    def __init__(self, object_id: _Optional[str] = ..., reason: _Optional[str] = ...) -> None: ...

class FoundObject(_message.Message):
    __slots__ = ("object_id", "position", "time_s")
    OBJECT_ID_FIELD_NUMBER: _ClassVar[int]
    POSITION_FIELD_NUMBER: _ClassVar[int]
    TIME_S_FIELD_NUMBER: _ClassVar[int]
    object_id: str
    position: Vec3
    time_s: float
    def __init__(self, object_id: _Optional[str] = ..., position: _Optional[_Union[Vec3, _Mapping]] = ..., time_s: _Optional[float] = ...) -> None: ...

class ProcessObservationReply(_message.Message):
    __slots__ = ("status", "message", "robot_id", "visible", "labelled", "ignored", "found", "done", "points_dropped", "exhausted")
    class LabelledEntry(_message.Message):
        __slots__ = ("key", "value")
        KEY_FIELD_NUMBER: _ClassVar[int]
        VALUE_FIELD_NUMBER: _ClassVar[int]
        key: str
        value: int
        def __init__(self, key: _Optional[str] = ..., value: _Optional[int] = ...) -> None: ...
    STATUS_FIELD_NUMBER: _ClassVar[int]
    MESSAGE_FIELD_NUMBER: _ClassVar[int]
    ROBOT_ID_FIELD_NUMBER: _ClassVar[int]
    VISIBLE_FIELD_NUMBER: _ClassVar[int]
    LABELLED_FIELD_NUMBER: _ClassVar[int]
    IGNORED_FIELD_NUMBER: _ClassVar[int]
    FOUND_FIELD_NUMBER: _ClassVar[int]
    DONE_FIELD_NUMBER: _ClassVar[int]
    POINTS_DROPPED_FIELD_NUMBER: _ClassVar[int]
    EXHAUSTED_FIELD_NUMBER: _ClassVar[int]
    status: Status
    message: str
    robot_id: str
    visible: int
    labelled: _containers.ScalarMap[str, int]
    ignored: _containers.RepeatedCompositeFieldContainer[IgnoredDetection]
    found: _containers.RepeatedCompositeFieldContainer[FoundObject]
    done: bool
    points_dropped: int
    exhausted: bool
    def __init__(self, status: _Optional[_Union[Status, str]] = ..., message: _Optional[str] = ..., robot_id: _Optional[str] = ..., visible: _Optional[int] = ..., labelled: _Optional[_Mapping[str, int]] = ..., ignored: _Optional[_Iterable[_Union[IgnoredDetection, _Mapping]]] = ..., found: _Optional[_Iterable[_Union[FoundObject, _Mapping]]] = ..., done: _Optional[bool] = ..., points_dropped: _Optional[int] = ..., exhausted: _Optional[bool] = ...) -> None: ...

class GetObjectBeliefsRequest(_message.Message):
    __slots__ = ("robot_id", "object_ids", "level", "summary_only")
    ROBOT_ID_FIELD_NUMBER: _ClassVar[int]
    OBJECT_IDS_FIELD_NUMBER: _ClassVar[int]
    LEVEL_FIELD_NUMBER: _ClassVar[int]
    SUMMARY_ONLY_FIELD_NUMBER: _ClassVar[int]
    robot_id: str
    object_ids: _containers.RepeatedScalarFieldContainer[str]
    level: int
    summary_only: bool
    def __init__(self, robot_id: _Optional[str] = ..., object_ids: _Optional[_Iterable[str]] = ..., level: _Optional[int] = ..., summary_only: _Optional[bool] = ...) -> None: ...

class ObjectBelief(_message.Message):
    __slots__ = ("object_id", "level", "voxel_size", "centers", "probs", "peak_position", "peak_prob", "found")
    OBJECT_ID_FIELD_NUMBER: _ClassVar[int]
    LEVEL_FIELD_NUMBER: _ClassVar[int]
    VOXEL_SIZE_FIELD_NUMBER: _ClassVar[int]
    CENTERS_FIELD_NUMBER: _ClassVar[int]
    PROBS_FIELD_NUMBER: _ClassVar[int]
    PEAK_POSITION_FIELD_NUMBER: _ClassVar[int]
    PEAK_PROB_FIELD_NUMBER: _ClassVar[int]
    FOUND_FIELD_NUMBER: _ClassVar[int]
    object_id: str
    level: int
    voxel_size: float
    centers: bytes
    probs: bytes
    peak_position: Vec3
    peak_prob: float
    found: bool
    def __init__(self, object_id: _Optional[str] = ..., level: _Optional[int] = ..., voxel_size: _Optional[float] = ..., centers: _Optional[bytes] = ..., probs: _Optional[bytes] = ..., peak_position: _Optional[_Union[Vec3, _Mapping]] = ..., peak_prob: _Optional[float] = ..., found: _Optional[bool] = ...) -> None: ...

class GetObjectBeliefsReply(_message.Message):
    __slots__ = ("status", "message", "robot_id", "beliefs")
    STATUS_FIELD_NUMBER: _ClassVar[int]
    MESSAGE_FIELD_NUMBER: _ClassVar[int]
    ROBOT_ID_FIELD_NUMBER: _ClassVar[int]
    BELIEFS_FIELD_NUMBER: _ClassVar[int]
    status: Status
    message: str
    robot_id: str
    beliefs: _containers.RepeatedCompositeFieldContainer[ObjectBelief]
    def __init__(self, status: _Optional[_Union[Status, str]] = ..., message: _Optional[str] = ..., robot_id: _Optional[str] = ..., beliefs: _Optional[_Iterable[_Union[ObjectBelief, _Mapping]]] = ...) -> None: ...

class GetRobotBeliefRequest(_message.Message):
    __slots__ = ("robot_id",)
    ROBOT_ID_FIELD_NUMBER: _ClassVar[int]
    robot_id: str
    def __init__(self, robot_id: _Optional[str] = ...) -> None: ...

class GetRobotBeliefReply(_message.Message):
    __slots__ = ("status", "message", "robot_id", "camera_pose", "found", "done", "pending_action_id", "exhausted")
    STATUS_FIELD_NUMBER: _ClassVar[int]
    MESSAGE_FIELD_NUMBER: _ClassVar[int]
    ROBOT_ID_FIELD_NUMBER: _ClassVar[int]
    CAMERA_POSE_FIELD_NUMBER: _ClassVar[int]
    FOUND_FIELD_NUMBER: _ClassVar[int]
    DONE_FIELD_NUMBER: _ClassVar[int]
    PENDING_ACTION_ID_FIELD_NUMBER: _ClassVar[int]
    EXHAUSTED_FIELD_NUMBER: _ClassVar[int]
    status: Status
    message: str
    robot_id: str
    camera_pose: Pose
    found: _containers.RepeatedCompositeFieldContainer[FoundObject]
    done: bool
    pending_action_id: str
    exhausted: bool
    def __init__(self, status: _Optional[_Union[Status, str]] = ..., message: _Optional[str] = ..., robot_id: _Optional[str] = ..., camera_pose: _Optional[_Union[Pose, _Mapping]] = ..., found: _Optional[_Iterable[_Union[FoundObject, _Mapping]]] = ..., done: _Optional[bool] = ..., pending_action_id: _Optional[str] = ..., exhausted: _Optional[bool] = ...) -> None: ...

class CreatePlannerRequest(_message.Message):
    __slots__ = ("robot_id", "config")
    ROBOT_ID_FIELD_NUMBER: _ClassVar[int]
    CONFIG_FIELD_NUMBER: _ClassVar[int]
    robot_id: str
    config: bytes
    def __init__(self, robot_id: _Optional[str] = ..., config: _Optional[bytes] = ...) -> None: ...

class CreatePlannerReply(_message.Message):
    __slots__ = ("status", "message", "robot_id")
    STATUS_FIELD_NUMBER: _ClassVar[int]
    MESSAGE_FIELD_NUMBER: _ClassVar[int]
    ROBOT_ID_FIELD_NUMBER: _ClassVar[int]
    status: Status
    message: str
    robot_id: str
    def __init__(self, status: _Optional[_Union[Status, str]] = ..., message: _Optional[str] = ..., robot_id: _Optional[str] = ...) -> None: ...

class PlanActionRequest(_message.Message):
    __slots__ = ("robot_id",)
    ROBOT_ID_FIELD_NUMBER: _ClassVar[int]
    robot_id: str
    def __init__(self, robot_id: _Optional[str] = ...) -> None: ...

class MoveAction(_message.Message):
    __slots__ = ("viewpoint",)
    VIEWPOINT_FIELD_NUMBER: _ClassVar[int]
    viewpoint: Pose
    def __init__(self, viewpoint: _Optional[_Union[Pose, _Mapping]] = ...) -> None: ...

class FindAction(_message.Message):
    __slots__ = ()
    def __init__(self) -> None: ...

class RegionRequest(_message.Message):
    __slots__ = ("box",)
    BOX_FIELD_NUMBER: _ClassVar[int]
    box: Box3D
    def __init__(self, box: _Optional[_Union[Box3D, _Mapping]] = ...) -> None: ...

class PlanActionReply(_message.Message):
    __slots__ = ("status", "message", "robot_id", "action_id", "move", "find", "region", "planning_time_s")
    STATUS_FIELD_NUMBER: _ClassVar[int]
    MESSAGE_FIELD_NUMBER: _ClassVar[int]
    ROBOT_ID_FIELD_NUMBER: _ClassVar[int]
    ACTION_ID_FIELD_NUMBER: _ClassVar[int]
    MOVE_FIELD_NUMBER: _ClassVar[int]
    FIND_FIELD_NUMBER: _ClassVar[int]
    REGION_FIELD_NUMBER: _ClassVar[int]
    PLANNING_TIME_S_FIELD_NUMBER: _ClassVar[int]
    status: Status
    message: str
    robot_id: str
    action_id: str
    move: MoveAction
    find: FindAction
    region: RegionRequest
    planning_time_s: float
    def __init__(self, status: _Optional[_Union[Status, str]] = ..., message: _Optional[str] = ..., robot_id: _Optional[str] = ..., action_id: _Optional[str] = ..., move: _Optional[_Union[MoveAction, _Mapping]] = ..., find: _Optional[_Union[FindAction, _Mapping]] = ..., region: _Optional[_Union[RegionRequest, _Mapping]] = ..., planning_time_s: _Optional[float] = ...) -> None: ...

class ListenServerRequest(_message.Message):
    __slots__ = ("robot_id",)
    ROBOT_ID_FIELD_NUMBER: _ClassVar[int]
    robot_id: str
    def __init__(self, robot_id: _Optional[str] = ...) -> None: ...

class ServerMessage(_message.Message):
    __slots__ = ("robot_id", "seq", "status", "message", "region_request", "found", "reset", "action_id")
    ROBOT_ID_FIELD_NUMBER: _ClassVar[int]
    SEQ_FIELD_NUMBER: _ClassVar[int]
    STATUS_FIELD_NUMBER: _ClassVar[int]
    MESSAGE_FIELD_NUMBER: _ClassVar[int]
    REGION_REQUEST_FIELD_NUMBER: _ClassVar[int]
    FOUND_FIELD_NUMBER: _ClassVar[int]
    RESET_FIELD_NUMBER: _ClassVar[int]
    ACTION_ID_FIELD_NUMBER: _ClassVar[int]
    robot_id: str
    seq: int
    status: Status
    message: str
    region_request: RegionRequest
    found: FoundObject
    reset: bool
    action_id: str
    def __init__(self, robot_id: _Optional[str] = ..., seq: _Optional[int] = ..., status: _Optional[_Union[Status, str]] = ..., message: _Optional[str] = ..., region_request: _Optional[_Union[RegionRequest, _Mapping]] = ..., found: _Optional[_Union[FoundObject, _Mapping]] = ..., reset: _Optional[bool] = ..., action_id: _Optional[str] = ...) -> None: ...

class ResetRequest(_message.Message):
    __slots__ = ("robot_id",)
    ROBOT_ID_FIELD_NUMBER: _ClassVar[int]
    robot_id: str
    def __init__(self, robot_id: _Optional[str] = ...) -> None: ...

class ResetReply(_message.Message):
    __slots__ = ("status", "message", "robot_id")
    STATUS_FIELD_NUMBER: _ClassVar[int]
    MESSAGE_FIELD_NUMBER: _ClassVar[int]
    ROBOT_ID_FIELD_NUMBER: _ClassVar[int]
    status: Status
    message: str
    robot_id: str
    def __init__(self, status: _Optional[_Union[Status, str]] = ..., message: _Optional[str] = ..., robot_id: _Optional[str] = ...) -> None: ...

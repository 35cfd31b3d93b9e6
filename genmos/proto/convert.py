"""Conversions between genmos.v1 wire messages and genmos dataclasses, with input validation.

Shared by the server (decoding requests, where every bad value raises :class:`WireError` naming
the field and the fix) and the client (encoding numpy arrays, decoding replies). Arrays are
packed little-endian bytes: points and centres float32 x, y, z triples, probabilities float64.
"""

from __future__ import annotations

import math

import numpy as np

from genmos.agent import Action, FindAction, FoundObject, MoveAction, RegionRequest
from genmos.geometry import Box3D, Pose
from genmos.proto import genmos_pb2 as pb
from genmos.types import Detection, UpdateReport

POINT_DTYPE = np.dtype("<f4")
PROB_DTYPE = np.dtype("<f8")
# A 2D (footprint) detection box labels its whole column: this tall, clipped to the octree.
COLUMN_HEIGHT = 1.0e4
# No search area is larger: a coordinate (pose, point, box) beyond this many metres from the
# origin is a unit or frame mistake, refused at the door (1e300 broke every later plan).
MAX_COORD_M = 1.0e5
# A rotation quaternion's norm before it is normalised: near 1 from any real client.
QUATERNION_NORM = (1.0e-6, 1.0e6)


class WireError(ValueError):
    """A request field is missing or malformed; the message names the field and the fix."""


# -- small values ---------------------------------------------------------------------------


def vec3_to_pb(v) -> pb.Vec3:
    x, y, z = (float(c) for c in v)
    return pb.Vec3(x=x, y=y, z=z)


def vec3_from_pb(v: pb.Vec3) -> tuple[float, float, float]:
    return (v.x, v.y, v.z)


def pose_to_pb(pose: Pose) -> pb.Pose:
    qx, qy, qz, qw = (float(c) for c in pose.quaternion)
    return pb.Pose(
        position=vec3_to_pb(pose.position), rotation=pb.Quaternion(x=qx, y=qy, z=qz, w=qw)
    )


def _check_coords(values, field: str, what: str) -> None:
    # scalar math on a few floats: numpy's per-call overhead was a sixth of a relayed call's
    if not all(math.isfinite(v) for v in values):
        raise WireError(f"{field}: {what} must be finite (no NaN or inf), got {values}")
    if max((abs(v) for v in values), default=0.0) > MAX_COORD_M:
        raise WireError(
            f"{field}: {what} {values} is more than {MAX_COORD_M:g} m from the origin: send "
            "metres in the search area's world frame"
        )


def pose_from_pb(msg: pb.Pose, field: str = "camera_pose") -> Pose:
    q = msg.rotation
    _check_coords(vec3_from_pb(msg.position), field, "position")
    quat = (q.x, q.y, q.z, q.w)
    lo, hi = QUATERNION_NORM
    # Python floats overflow to inf, never raise: a huge component fails the range check
    finite = all(math.isfinite(c) for c in quat)
    norm = math.sqrt(sum(c * c for c in quat)) if finite else math.nan
    if not lo <= norm <= hi:  # also false for NaN and inf
        raise WireError(
            f"{field}: rotation ({q.x:g}, {q.y:g}, {q.z:g}, {q.w:g}) is not a rotation quaternion "
            f"x, y, z, w: expected finite values with a norm in [{lo:g}, {hi:g}] (a unit "
            "quaternion; (0, 0, 0, 1) is no rotation)"
        )
    try:
        return Pose(vec3_from_pb(msg.position), (q.x, q.y, q.z, q.w))
    except ValueError as exc:
        raise WireError(
            f"{field}: {exc} (send a finite position and a non-zero quaternion x, y, z, w)"
        ) from None


def required_pose(request, field: str = "camera_pose") -> Pose:
    if not request.HasField(field):
        raise WireError(f"{field}: required (the camera pose in the world, optical frame)")
    return pose_from_pb(getattr(request, field), field)


def box3d_to_pb(box: Box3D) -> pb.Box3D:
    return pb.Box3D(center=vec3_to_pb(box.center), size=vec3_to_pb(box.size))


def box3d_from_pb(msg: pb.Box3D, field: str) -> Box3D:
    _check_coords(vec3_from_pb(msg.center), field, "center")
    _check_coords(vec3_from_pb(msg.size), field, "size")
    try:
        return Box3D(vec3_from_pb(msg.center), vec3_from_pb(msg.size))
    except ValueError as exc:
        raise WireError(f"{field}: {exc}") from None


def box2d_to_column(msg: pb.Box2D, field: str) -> Box3D:
    """A ground footprint as a tall box (the detection then labels the whole column)."""
    lo = np.array([msg.x_min, msg.y_min])
    hi = np.array([msg.x_max, msg.y_max])
    if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi)) and np.all(hi > lo)):
        raise WireError(
            f"{field}: expected finite x_min < x_max and y_min < y_max, got {msg}".strip()
        )
    _check_coords([*lo, *hi], field, "corners")
    centre = [*((lo + hi) / 2), 0.0]
    return Box3D(centre, [*(hi - lo), COLUMN_HEIGHT])


# -- arrays ---------------------------------------------------------------------------------


def points_to_bytes(points: np.ndarray | None, field: str = "point_cloud") -> bytes:
    """(N, 3) world points -> packed float32; refuses non-finite values before they travel."""
    if points is None:
        return b""
    arr = np.asarray(points, dtype=np.float64)
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise WireError(f"{field}: expected an (N, 3) array of points, got shape {arr.shape}")
    return np.ascontiguousarray(arr, dtype=POINT_DTYPE).tobytes()


def points_from_bytes(data: bytes, field: str = "point_cloud.xyz") -> np.ndarray | None:
    """Packed float32 xyz -> (N, 3) float64 (None when empty); every value must be finite."""
    if not data:
        return None
    if len(data) % (3 * POINT_DTYPE.itemsize):
        raise WireError(
            f"{field}: {len(data)} bytes is not a whole number of points "
            f"(each point is 3 little-endian float32 = 12 bytes)"
        )
    pts = np.frombuffer(data, dtype=POINT_DTYPE).reshape(-1, 3)
    bad = ~np.isfinite(pts).all(axis=1)
    if bad.any():
        first = int(np.flatnonzero(bad)[0])
        raise WireError(
            f"{field}: {int(bad.sum())} of {len(pts)} points are not finite (NaN or inf; first at "
            f"index {first}): drop them before sending"
        )
    far = np.abs(pts).max(axis=1) > MAX_COORD_M
    if far.any():
        first = int(np.flatnonzero(far)[0])
        raise WireError(
            f"{field}: {int(far.sum())} of {len(pts)} points are more than {MAX_COORD_M:g} m from "
            f"the origin (first at index {first}: {pts[first].tolist()}): send metres in the "
            "search area's world frame"
        )
    return pts.astype(np.float64)


def centres_from_bytes(data: bytes) -> np.ndarray:
    return np.frombuffer(data, dtype=POINT_DTYPE).reshape(-1, 3).astype(np.float64)


def probs_from_bytes(data: bytes) -> np.ndarray:
    return np.frombuffer(data, dtype=PROB_DTYPE).copy()


# -- detections, observations, actions ------------------------------------------------------


def detection_to_pb(det: Detection) -> pb.Detection:
    msg = pb.Detection(object_id=det.object_id, score=float(det.score))
    if det.box is not None:
        msg.box_3d.CopyFrom(box3d_to_pb(det.box))
    return msg


def detections_to_pb(detections) -> list[pb.Detection]:
    """The detections a remote agent is sent: all but the beyond-depth ones, which the wire
    has no field for (sent as plain boxes they would count as boxes from depth, for Find)."""
    return [detection_to_pb(d) for d in detections if not d.beyond_depth]


def detection_from_pb(msg: pb.Detection, index: int) -> Detection:
    field = f"detections[{index}]"
    if not msg.object_id:
        raise WireError(f"{field}.object_id: required (the detector's label of the target)")
    if not np.isfinite(msg.score):
        raise WireError(f"{field}.score: expected a finite number, got {msg.score}")
    which = msg.WhichOneof("box")
    if which == "box_3d":
        box = box3d_from_pb(msg.box_3d, f"{field}.box_3d")
    elif which == "box_2d":
        box = box2d_to_column(msg.box_2d, f"{field}.box_2d")
    else:
        box = None
    return Detection(msg.object_id, box, msg.score if msg.score else 1.0)


def report_from_pb(msg: pb.ProcessObservationReply) -> UpdateReport:
    ignored = [(Detection(i.object_id), i.reason) for i in msg.ignored]
    return UpdateReport(visible=msg.visible, labelled=dict(msg.labelled), ignored=ignored)


def found_to_pb(f: FoundObject) -> pb.FoundObject:
    return pb.FoundObject(
        object_id=f.object_id, position=vec3_to_pb(f.position), time_s=float(f.time_s)
    )


def found_from_pb(msg: pb.FoundObject) -> FoundObject:
    return FoundObject(msg.object_id, vec3_from_pb(msg.position), msg.time_s)


def action_into_pb(action: Action, reply: pb.PlanActionReply) -> None:
    reply.action_id = action.action_id
    if isinstance(action, MoveAction):
        reply.move.viewpoint.CopyFrom(pose_to_pb(action.viewpoint))
    elif isinstance(action, FindAction):
        reply.find.SetInParent()
    elif isinstance(action, RegionRequest):
        reply.region.box.CopyFrom(box3d_to_pb(action.box))
    else:
        raise TypeError(
            f"the agent planned {action!r}: not a MoveAction, FindAction or RegionRequest"
        )


def action_from_pb(reply: pb.PlanActionReply) -> Action:
    which = reply.WhichOneof("action")
    if which == "move":
        return MoveAction(reply.action_id, pose_from_pb(reply.move.viewpoint, "move.viewpoint"))
    if which == "find":
        return FindAction(reply.action_id)
    if which == "region":
        return RegionRequest(reply.action_id, box3d_from_pb(reply.region.box, "region.box"))
    raise WireError("PlanActionReply carries no action (expected move, find or region)")

"""ROS 2 message layouts as Cyclone DDS IDL structs, so the bridge speaks to ROS 2 without rclpy.

A ROS 2 message `pkg/msg/Name` travels on DDS as the type `pkg::msg::dds_::Name_` (ROS 2's
rosidl naming), with the fields of its `.msg` file in order; a ROS 2 topic `/name` is the DDS
topic `rt/name`. The layouts below are those of ROS 2 Humble and later (builtin_interfaces,
std_msgs, geometry_msgs, nav_msgs) and of `people_msgs/People` (wg-perception/people, ROS 2 branch).
"""


from dataclasses import dataclass, field

from cyclonedds.idl import IdlStruct
from cyclonedds.idl.types import array, float64, int32, sequence, uint32

COVARIANCE = 36


def ros_topic(name: str) -> str:
    """The DDS topic of ROS 2 topic `name` (`/cmd_vel` -> `rt/cmd_vel`)."""
    return "rt/" + name.lstrip("/")


@dataclass
class Time(IdlStruct, typename="builtin_interfaces::msg::dds_::Time_"):
    """builtin_interfaces/Time."""

    sec: int32 = 0
    nanosec: uint32 = 0


@dataclass
class Header(IdlStruct, typename="std_msgs::msg::dds_::Header_"):
    """std_msgs/Header."""

    stamp: Time = field(default_factory=Time)
    frame_id: str = ""


@dataclass
class Vector3(IdlStruct, typename="geometry_msgs::msg::dds_::Vector3_"):
    """geometry_msgs/Vector3."""

    x: float64 = 0.0
    y: float64 = 0.0
    z: float64 = 0.0


@dataclass
class Point(IdlStruct, typename="geometry_msgs::msg::dds_::Point_"):
    """geometry_msgs/Point."""

    x: float64 = 0.0
    y: float64 = 0.0
    z: float64 = 0.0


@dataclass
class Quaternion(IdlStruct, typename="geometry_msgs::msg::dds_::Quaternion_"):
    """geometry_msgs/Quaternion."""

    x: float64 = 0.0
    y: float64 = 0.0
    z: float64 = 0.0
    w: float64 = 1.0


@dataclass
class Pose(IdlStruct, typename="geometry_msgs::msg::dds_::Pose_"):
    """geometry_msgs/Pose."""

    position: Point = field(default_factory=Point)
    orientation: Quaternion = field(default_factory=Quaternion)


@dataclass
class PoseStamped(IdlStruct, typename="geometry_msgs::msg::dds_::PoseStamped_"):
    """geometry_msgs/PoseStamped (the goal)."""

    header: Header = field(default_factory=Header)
    pose: Pose = field(default_factory=Pose)


@dataclass
class PoseWithCovariance(IdlStruct, typename="geometry_msgs::msg::dds_::PoseWithCovariance_"):
    """geometry_msgs/PoseWithCovariance."""

    pose: Pose = field(default_factory=Pose)
    covariance: array[float64, COVARIANCE] = field(default_factory=lambda: [0.0] * COVARIANCE)


@dataclass
class Twist(IdlStruct, typename="geometry_msgs::msg::dds_::Twist_"):
    """geometry_msgs/Twist (the command on cmd_vel)."""

    linear: Vector3 = field(default_factory=Vector3)
    angular: Vector3 = field(default_factory=Vector3)


@dataclass
class TwistWithCovariance(IdlStruct, typename="geometry_msgs::msg::dds_::TwistWithCovariance_"):
    """geometry_msgs/TwistWithCovariance."""

    twist: Twist = field(default_factory=Twist)
    covariance: array[float64, COVARIANCE] = field(default_factory=lambda: [0.0] * COVARIANCE)


@dataclass
class Odometry(IdlStruct, typename="nav_msgs::msg::dds_::Odometry_"):
    """nav_msgs/Odometry: pose in `header.frame_id`, twist in `child_frame_id` (the robot's body)."""

    header: Header = field(default_factory=Header)
    child_frame_id: str = ""
    pose: PoseWithCovariance = field(default_factory=PoseWithCovariance)
    twist: TwistWithCovariance = field(default_factory=TwistWithCovariance)


@dataclass
class Person(IdlStruct, typename="people_msgs::msg::dds_::Person_"):
    """people_msgs/Person: a tracked person; the layout carries no radius (the bridge assumes one)."""

    name: str = ""
    position: Point = field(default_factory=Point)
    velocity: Point = field(default_factory=Point)
    reliability: float64 = 1.0
    tagnames: sequence[str] = field(default_factory=list)
    tags: sequence[str] = field(default_factory=list)


@dataclass
class People(IdlStruct, typename="people_msgs::msg::dds_::People_"):
    """people_msgs/People: everyone tracked at `header.stamp`, in `header.frame_id`."""

    header: Header = field(default_factory=Header)
    people: sequence[Person] = field(default_factory=list)


@dataclass
class String(IdlStruct, typename="std_msgs::msg::dds_::String_"):
    """std_msgs/String (the bridge's status, one JSON object per message)."""

    data: str = ""


def stamp_seconds(header: Header) -> float | None:
    """`header.stamp` in seconds since the epoch, or None for an unstamped message (stamp 0)."""
    if header.stamp.sec == 0 and header.stamp.nanosec == 0:
        return None
    return header.stamp.sec + header.stamp.nanosec * 1e-9


def stamp(seconds: float) -> Time:
    """A builtin_interfaces/Time for `seconds` since the epoch."""
    sec = int(seconds // 1)
    return Time(sec=sec, nanosec=min(int(round((seconds - sec) * 1e9)), 999_999_999))

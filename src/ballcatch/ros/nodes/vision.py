"""Node: vision — RGB image + organised point cloud -> ball point and marker.

    python -m ballcatch.ros.nodes.vision _detector:=fused

Subscribes  /camera/rgb/image_color (sensor_msgs/Image: rgb8, bgr8, rgba8, bgra8)
            /camera/depth/points (sensor_msgs/PointCloud2, organised, registered to the image,
            camera optical frame), time-synchronised (message_filters.ApproximateTimeSynchronizer)
Publishes   /ballCord (geometry_msgs/PointStamped, world frame, the image's stamp)
            /ball3D (visualization_msgs/Marker)
            /ballcatch/latency, /ballcatch/status
Parameters  ~detector (fused: colour + depth; color; cloud — ballcatch.perception.detectors),
            ~cam2world (16 numbers, row-major 4 x 4 camera -> world; default: the default
            Kinect pose of ballcatch.perception.camera), ~slop (s, 0.01), ~frame_id (world)

Intrinsics: the Kinect v1's, scaled to the image width (640 px = 1). The depth
is the cloud's z channel (NaN -> no data); the detector is the perception
package's (:func:`ballcatch.perception.camera_loop.locate_ball`).
"""

from __future__ import annotations

import sys
import time

import numpy as np

from ballcatch.ros.nodes import common


class VisionNode:
    def __init__(self) -> None:
        import message_filters
        import rospy
        from geometry_msgs.msg import PointStamped
        from sensor_msgs.msg import Image, PointCloud2
        from visualization_msgs.msg import Marker

        from ballcatch.perception.camera import check_rigid, default_cam2world
        from ballcatch.perception.detectors import DETECTORS, make_detector
        from ballcatch.ros.topics import BALL_MARKER, BALL_POINT, CAMERA_POINTS, CAMERA_RGB

        self.detector = make_detector(common.choice("detector", "fused", DETECTORS))
        pose = rospy.get_param("~cam2world", None)
        if pose is None:
            self.cam2world = default_cam2world()
        else:
            try:
                self.cam2world = check_rigid(np.asarray(pose, float).reshape(4, 4), "~cam2world")
            except (TypeError, ValueError) as e:
                raise common.ParamError(f"parameter ~cam2world: {e}") from None
        self.frame = common.param("frame_id", "world", str)
        self.cameras: dict[tuple[int, int], object] = {}
        self.reporter = common.Reporter("vision")
        self.pub_ball = self.reporter.watch(
            "ball", rospy.Publisher(BALL_POINT, PointStamped, queue_size=10))
        self.pub_marker = rospy.Publisher(BALL_MARKER, Marker, queue_size=10)
        subs = [message_filters.Subscriber(CAMERA_RGB, Image, queue_size=2, buff_size=2**24,
                                           tcp_nodelay=True),
                message_filters.Subscriber(CAMERA_POINTS, PointCloud2, queue_size=2,
                                           buff_size=2**25, tcp_nodelay=True)]
        self.sync = message_filters.ApproximateTimeSynchronizer(
            subs, queue_size=5, slop=common.positive("slop", 0.01))
        self.sync.registerCallback(self.on_frame)

    def camera(self, width: int, height: int):
        """The camera for an image size: Kinect v1 intrinsics scaled to the width."""
        from ballcatch.perception.camera import KINECT_V1, Camera

        cam = self.cameras.get((width, height))
        if cam is None:
            intr = KINECT_V1.scaled(width / KINECT_V1.width)
            if intr.shape != (height, width):
                raise ValueError(f"image {width} x {height} is not a scaled Kinect v1 image")
            cam = self.cameras[(width, height)] = Camera(intr, self.cam2world)
        return cam

    def on_frame(self, img, cloud) -> None:
        from ballcatch.io.rgbd_msgs import cloud_depth, cloud_to_xyz, image_to_bgr
        from ballcatch.perception.camera_loop import locate_ball
        from ballcatch.ros.messages import ball_marker, point_stamped

        t_in = time.perf_counter()
        try:
            bgr = image_to_bgr(img.encoding, img.height, img.width, img.step, img.data)
            xyz = cloud_to_xyz(cloud.height, cloud.width, cloud.fields, cloud.point_step,
                               cloud.row_step, cloud.data, cloud.is_bigendian)
            if xyz.shape[:2] != bgr.shape[:2]:
                raise ValueError(f"cloud {xyz.shape[1]} x {xyz.shape[0]} is not registered to "
                                 f"the image {bgr.shape[1]} x {bgr.shape[0]}")
            cam = self.camera(img.width, img.height)
            point, _ = locate_ball(bgr, cloud_depth(xyz), cam, self.detector)
        except ValueError as e:
            self.reporter.report(img.header.stamp, t_in, False, str(e))
            return
        if point is None:
            self.reporter.report(img.header.stamp, t_in, False)
            return
        self.pub_ball.publish(point_stamped(point, stamp=img.header.stamp, frame_id=self.frame))
        self.reporter.report(img.header.stamp, t_in, True)
        self.pub_marker.publish(ball_marker(point, stamp=img.header.stamp, frame_id=self.frame))


def main() -> int:
    return common.run("vision", VisionNode)


if __name__ == "__main__":
    sys.exit(main())

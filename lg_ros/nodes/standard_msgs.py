"""A drop as standard ROS messages: geometry_msgs wrenches and a visualization_msgs drawing.

Frame (REP-103): `frame_id` (default `ground`) has z up, x forward and y to the left; its
origin is the tire's contact point on the runway and z = 0 the runway surface. The gear
stands on the z axis and moves only along it, so every force is along z and has no moment
about the origin:

- ground reaction: the force of the runway on the tire, (0, 0, Ft), Ft >= 0;
- strut force: the force of the shock absorber on the upper structure (rod 1 and the
  fuselage mass), (0, 0, Fs), compression positive, so a loaded strut pushes it up.

Heights in the drawing follow MODEL.md §1 (displacements u downward positive from the
configuration at touchdown): the axle is at R_tire - u7, the top of rod 2 `l2` above its
bottom, the strut's free length `s_max - s` between rod 2 and rod 1, the fuselage mass on
top of rod 1. The rods' axial deformation (micrometres) is drawn but not visible.
"""
from __future__ import annotations

import math

import numpy as np
from geometry_msgs.msg import Point, Quaternion
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker, MarkerArray

from lg_ros.nodes.cdr_records import serialise_rows
from lg_ros.nodes.conversions import sample_stamps_ns, stamp_columns

FORCE_SCALE = 1e-5          # [m/N] arrow length per newton: 1 m per 100 kN
WHEEL_WIDTH = 0.25          # [m] drawn tire width
FUSELAGE_SIZE = (0.8, 0.8, 0.4)   # [m] the box drawn for the upper mass M
MARKER_NS = 'landing_gear'
ARROW_Y = -(WHEEL_WIDTH / 2 + 0.15)   # [m] the force arrow stands beside the wheel, on its right
# marker ids, one per part, so each MarkerArray replaces the previous drawing
GROUND, WHEEL, ROD2, STRUT, ROD1, FUSELAGE, FORCE_ARROW, LABEL = range(8)
_AXLE_ALONG_Y = Quaternion(x=math.sqrt(0.5), y=0.0, z=0.0, w=math.sqrt(0.5))


def wrench_cdr(result, start_ns: int, frame_id: str) -> dict[str, list[bytes]]:
    """The serialised ground reaction and strut force (WrenchStamped, keys ground_reaction
    and strut_wrench) of every output sample, stamped like the lg_interfaces ones."""
    n = len(result.t)
    stamp = stamp_columns(sample_stamps_ns(result, start_ns))
    return {topic: serialise_rows('geometry_msgs/msg/WrenchStamped', n, {
        **stamp, 'wrench.force.z': np.asarray(getattr(result, force), dtype=float)},
        {'header.frame_id': frame_id})
        for topic, force in (('ground_reaction', 'tire_force'), ('strut_wrench', 'strut_force'))}


def _color(r: float, g: float, b: float, a: float = 1.0) -> ColorRGBA:
    return ColorRGBA(r=r, g=g, b=b, a=a)


class GearDrawing:
    """MarkerArrays of one gear: fuselage mass, rods, strut, wheel/tire, ground, force arrow.

    `markers` refills one MarkerArray in place (building 8 Markers per sample cost more than
    publishing them): publish, i.e. serialise, it before the next call.
    """

    def __init__(self, gear, frame_id: str) -> None:
        self.frame_id = frame_id
        radius = float(gear.R_tire)
        r1, r2, rs = (math.sqrt(a / math.pi) for a in (gear.A1, gear.A2, gear.A))
        # Heights at touchdown (u = 0): rod 2 nodes 4..7 from its top down to the axle,
        # rod 1 nodes 0..3 from the fuselage down to the strut's upper end.
        axle = radius
        rod2 = axle + gear.l2 * np.array([1.0, 2 / 3, 1 / 3, 0.0])
        rod1 = axle + gear.l2 + gear.s_max + gear.l1 * np.array([1.0, 2 / 3, 1 / 3, 0.0])
        self.reference_z = np.concatenate([rod1, rod2])
        self._array = MarkerArray(markers=[
            self._marker(GROUND, Marker.CUBE, (0.0, 0.0, -0.01), (3.0, 3.0, 0.02),
                         _color(0.45, 0.45, 0.45)),
            self._marker(WHEEL, Marker.CYLINDER, (0.0, 0.0, axle),
                         (2 * radius, 2 * radius, WHEEL_WIDTH),
                         _color(0.1, 0.1, 0.1), _AXLE_ALONG_Y),
            self._marker(ROD2, Marker.CYLINDER, (0.0, 0.0, 0.0), (2 * r2, 2 * r2, 0.0),
                         _color(0.75, 0.75, 0.8)),
            self._marker(STRUT, Marker.CYLINDER, (0.0, 0.0, 0.0), (2 * rs, 2 * rs, 0.0),
                         _color(0.95, 0.6, 0.1, 0.8)),
            self._marker(ROD1, Marker.CYLINDER, (0.0, 0.0, 0.0), (2 * r1, 2 * r1, 0.0),
                         _color(0.6, 0.6, 0.7)),
            self._marker(FUSELAGE, Marker.CUBE, (0.0, 0.0, 0.0), FUSELAGE_SIZE,
                         _color(0.2, 0.4, 0.8)),
            self._marker(FORCE_ARROW, Marker.ARROW, (0.0, 0.0, 0.0), (0.04, 0.08, 0.1),
                         _color(0.9, 0.1, 0.1), points=[Point(y=ARROW_Y), Point(y=ARROW_Y)]),
            self._marker(LABEL, Marker.TEXT_VIEW_FACING, (0.0, 0.0, 0.0), (0.0, 0.0, 0.12),
                         _color(1.0, 1.0, 1.0)),
        ])

    def markers(self, drop_id: int, t: float, nodal_displacement, tire_force: float,
                stroke: float, stamp) -> MarkerArray:
        """The drawing at one output sample (the same MarkerArray each call, refilled)."""
        z = self.reference_z - np.asarray(nodal_displacement, dtype=float)
        top, rod1_bottom, rod2_top, axle = (float(v) for v in z[[0, 3, 4, 7]])
        force = max(float(tire_force), 0.0)
        parts = self._array.markers
        parts[WHEEL].pose.position.z = axle
        _place_column(parts[ROD2], axle, rod2_top)
        _place_column(parts[STRUT], rod2_top, rod1_bottom)
        _place_column(parts[ROD1], rod1_bottom, top)
        parts[FUSELAGE].pose.position.z = top + FUSELAGE_SIZE[2] / 2
        parts[FORCE_ARROW].points[1].z = max(force * FORCE_SCALE, 1e-3)
        parts[LABEL].pose.position.z = top + FUSELAGE_SIZE[2] + 0.25
        parts[LABEL].text = (f'drop {drop_id}  t = {t:.3f} s\n'
                             f'Ft = {force / 1e3:.1f} kN  s = {stroke:.3f} m')
        for marker in parts:
            marker.header.stamp = stamp
        return self._array

    def _marker(self, marker_id: int, kind: int, position, scale, color: ColorRGBA,
                orientation: Quaternion | None = None, points=()) -> Marker:
        marker = Marker()   # action ADD, identity orientation, lifetime 0 (until replaced)
        marker.header.frame_id = self.frame_id
        marker.ns, marker.id, marker.type, marker.color = MARKER_NS, marker_id, kind, color
        p, s = marker.pose.position, marker.scale
        p.x, p.y, p.z = (float(v) for v in position)
        s.x, s.y, s.z = (float(v) for v in scale)
        if orientation is not None:
            marker.pose.orientation = orientation
        if points:
            marker.points = list(points)
        return marker


def _place_column(marker: Marker, bottom: float, top: float) -> None:
    """A vertical cylinder from `bottom` to `top` (at least 1 mm long)."""
    length = max(top - bottom, 1e-3)
    marker.pose.position.z = bottom + length / 2
    marker.scale.z = length

"""The ball against the shipped robots' feet in the simulation (issue 14, the ball outcome).

The G1's foot (its ankle-roll link) carries only four 5 mm corner spheres, which the simulation
uses as sole points and keeps off the ball: without a foot shape the ball was first touched on
its top by the ankle-pitch link, 23 ms after the planned impact. The simulation gives such a foot
the convex hull of its visual mesh (or a box over its sole rectangle); feet that have a collision
volume keep theirs. The toe frame (the planned contact) is the front of the foot's shape.
"""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("trimesh")


def _foot_boxes(name):
    from pydrake.geometry import SceneGraph
    from pydrake.multibody.plant import MultibodyPlant

    from drakevia.model.loading import load_model
    from drakevia.model.meshes import MeshFilter
    from drakevia.model.robot_plant import add_robot
    from drakevia.sim.robot_geometry import missing_foot_boxes

    config = load_model(name).config
    plant = MultibodyPlant(1e-3)
    scene_graph = SceneGraph()
    plant.RegisterAsSourceForSceneGraph(scene_graph)
    robot = add_robot(plant, config, MeshFilter())
    inspector = scene_graph.model_inspector()
    return plant, robot, config, missing_foot_boxes(plant, robot, config, inspector), inspector


def _in_sole(plant, robot, config, index, pose, vertices):
    frame = next(plant.GetFrameByName(f, robot) for f in config.sole_rectangles_m
                 if plant.GetFrameByName(f, robot).body().index() == index)
    return frame, frame.GetFixedPoseInBodyFrame().inverse().multiply(pose).multiply(vertices.T).T


def test_a_foot_of_spheres_gets_the_hull_of_its_visual_mesh():
    from pydrake.geometry import Convex

    plant, robot, config, shapes, _ = _foot_boxes("g1")
    assert len(shapes) == 2  # both feet: four corner spheres each
    for index, pose, shape in shapes:
        assert isinstance(shape, Convex)
        hull = shape.GetConvexHull()
        frame, v = _in_sole(plant, robot, config, index, pose,
                            np.array([hull.vertex(k) for k in range(hull.num_vertices())]))
        rect = config.sole_rectangles_m[frame.name()]
        assert v[:, 2].min() == pytest.approx(0.0, abs=1e-3)  # its bottom is the sole plane
        assert v[:, 0].min() <= rect.x_m[0] and v[:, 0].max() >= rect.x_m[1]  # it covers the sole


def test_without_a_readable_visual_mesh_the_foot_is_a_box_over_its_sole(monkeypatch):
    from pydrake.geometry import Box

    import drakevia.sim.robot_geometry as geometry

    monkeypatch.setattr(geometry, "_visual_hull", lambda *args: None)  # as with an STL visual, unconverted
    plant, robot, config, shapes, _ = _foot_boxes("g1")
    assert len(shapes) == 2
    for index, pose, box in shapes:
        assert isinstance(box, Box)
        frame, corners = _in_sole(plant, robot, config, index, pose, np.array(
            [[a, b, c] for a in (-1, 1) for b in (-1, 1) for c in (-1, 1)]) * np.array(
            [box.width(), box.depth(), box.height()]) / 2)
        rect = config.sole_rectangles_m[frame.name()]
        np.testing.assert_allclose(corners.min(axis=0), [rect.x_m[0], rect.y_m[0], 0.0], atol=1e-12)
        np.testing.assert_allclose(corners.max(axis=0), [rect.x_m[1], rect.y_m[1], 0.035], atol=1e-12)


@pytest.mark.parametrize("name", ["hoap3", "talos", "icub"])
def test_a_foot_with_a_collision_volume_keeps_its_own(name):
    assert _foot_boxes(name)[3] == []


def _foot_front_m(name):
    """The foremost x (m) of the kicking foot's collision shapes in the kicking sole frame, within 2 cm of
    the sole plane, and the toe frame's x."""
    from pydrake.geometry import Box, Convex, Mesh

    from drakevia.sim.robot_geometry import welded_group

    plant, robot, config, extra, inspector = _foot_boxes(name)
    sole = plant.GetFrameByName(config.kicking_sole_frame, robot)
    toe = plant.GetFrameByName(config.kicking_toe_frame, robot)
    shapes = [(plant.get_body(i).body_frame(), inspector.GetPoseInFrame(g), inspector.GetShape(g))
              for i in welded_group(plant, sole.body())
              for g in plant.GetCollisionGeometriesForBody(plant.get_body(i))]
    shapes += [(plant.get_body(i).body_frame(), pose, shape) for i, pose, shape in extra
               if i == sole.body().index()]
    plant.Finalize()
    ctx = plant.CreateDefaultContext()
    front = -np.inf
    for frame, pose, shape in shapes:
        if isinstance(shape, (Convex, Mesh)):
            hull = shape.GetConvexHull()
            v = np.array([hull.vertex(k) for k in range(hull.num_vertices())])
        elif isinstance(shape, Box):
            corners = np.array([[a, b, c] for a in (-1, 1) for b in (-1, 1) for c in (-1, 1)])
            v = corners * np.array([shape.width(), shape.depth(), shape.height()]) / 2
        else:
            continue
        w = plant.CalcRelativeTransform(ctx, sole, frame).multiply(pose).multiply(v.T).T
        low = w[:, 2] < 0.02
        if low.any():
            front = max(front, float(w[low, 0].max()))
    return front, float(plant.CalcRelativeTransform(ctx, sole, toe).translation()[0])


@pytest.mark.parametrize("name", ["g1", "talos", "icub"])
def test_the_toe_is_the_front_of_the_foot(name):
    """The planned contact point (the toe frame) is where the simulated foot is foremost: a foot that
    reached past it met the ball early (G1: 22 mm, Talos 5 mm, iCub 7 mm before)."""
    front, toe = _foot_front_m(name)
    assert abs(front - toe) <= 1e-3, (front, toe)

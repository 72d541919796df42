"""The ball against the shipped robots' feet in the simulation (issue 14, the ball outcome).

The G1's foot (its ankle-roll link) carries only four 5 mm corner spheres, which the simulation
uses as sole points and keeps off the ball: without a foot shape the ball was first touched on
its top by the ankle-pitch link, 23 ms after the planned impact. The simulation gives such a foot
a box over its sole rectangle; feet that have a collision volume keep theirs.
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
    return plant, robot, config, missing_foot_boxes(plant, robot, config, scene_graph.model_inspector())


def test_a_foot_of_spheres_gets_a_box_over_its_sole_rectangle():
    plant, robot, config, boxes = _foot_boxes("g1")
    assert len(boxes) == 2  # both feet: four corner spheres each
    for index, pose, box in boxes:
        frame = next(plant.GetFrameByName(f, robot) for f in config.sole_rectangles_m
                     if plant.GetFrameByName(f, robot).body().index() == index)
        rect = config.sole_rectangles_m[frame.name()]
        assert (box.width(), box.depth()) == pytest.approx((np.ptp(rect.x_m), np.ptp(rect.y_m)))
        assert box.height() == pytest.approx(0.035)  # sole plane 35 mm below the ankle-roll link
        # in the sole frame: bottom face on the sole plane, front face through the toe (x = 0.12)
        X_SG = frame.GetFixedPoseInBodyFrame().inverse().multiply(pose)
        c = X_SG.translation()
        assert c[2] - box.height() / 2 == pytest.approx(0.0, abs=1e-12)
        assert c[0] + box.width() / 2 == pytest.approx(rect.x_m[1], abs=1e-12)
        np.testing.assert_allclose(X_SG.rotation().matrix(), np.eye(3), atol=1e-12)


@pytest.mark.parametrize("name", ["hoap3", "talos", "icub"])
def test_a_foot_with_a_collision_volume_keeps_its_own(name):
    assert _foot_boxes(name)[3] == []

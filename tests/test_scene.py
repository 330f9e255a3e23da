import mujoco
import numpy as np
import pytest

from paint_data.errors import ConfigError
from paint_data.sim.scene import PayloadConfig, RobotMount, build_scene
from paint_data.sim.terrain import TerrainConfig, make_terrain


def _grip_and_grasp(scene, k):
    data = mujoco.MjData(scene.model)
    data.qpos[:] = scene.init_qpos
    mujoco.mj_forward(scene.model, data)
    return data.site(f"r{k}/grip").xpos.copy(), data.site(f"payload/grasp{k}").xpos.copy(), data


def test_single_robot_scene_matches_the_model_facts(assets):
    scene = build_scene(PayloadConfig(preset="short", mass_kg=4.0), assets=assets)
    model = scene.model
    assert model.nu == 19 and model.opt.timestep == 0.01
    assert model.nq == 26 + 7 and model.nv == 25 + 6  # robot + free payload
    assert not any(model.geom_type == mujoco.mjtGeom.mjGEOM_MESH)
    assert model.nmesh == 0
    robot_mass = model.body_subtreemass[model.body("r0/body").id]
    assert abs(robot_mass - 39.1) < 0.1
    assert abs(model.body_mass[model.body("payload").id] - 4.0) < 1e-12
    grip, grasp, data = _grip_and_grasp(scene, 0)
    np.testing.assert_allclose(grip, grasp, atol=1e-9)
    partner = data.site("payload/partner").xpos
    assert abs(np.linalg.norm(partner - grasp) - 0.8) < 1e-9


def test_long_preset_and_payload_validation(assets):
    scene = build_scene(PayloadConfig(preset="long"), assets=assets)
    size = scene.model.geom_size[scene.model.geom("payload").id]
    assert abs(2 * size[0] - 1.6) < 1e-12
    with pytest.raises(ConfigError, match="payload mass must be a finite mass from 0 to 1000 kg"):
        PayloadConfig(mass_kg=-1.0)
    with pytest.raises(ConfigError, match="unknown payload preset 'huge'"):
        PayloadConfig(preset="huge")


def test_two_robots_share_one_payload(assets):
    payload = PayloadConfig(preset="long")
    mounts = [RobotMount((-0.8, 0.0), 0.0), RobotMount((0.8, 0.0), np.pi)]
    scene = build_scene(payload, mounts=mounts, assets=assets)
    assert scene.model.nu == 38 and scene.model.neq == 2
    for k in range(2):
        grip, grasp, _ = _grip_and_grasp(scene, k)
        np.testing.assert_allclose(grip, grasp, atol=1e-9)
    with pytest.raises(ConfigError, match="1 to 8 robots"):
        build_scene(payload, mounts=mounts * 5, assets=assets)


@pytest.mark.parametrize("kind", ["rough", "steps"])
def test_heightfield_terrains_compile_and_match_their_parameters(assets, kind):
    config = TerrainConfig(kind=kind, rough_amplitude_m=0.05, step_height_m=0.07)
    terrain = make_terrain(config)
    if kind == "rough":
        assert abs(terrain.heights.max() - terrain.heights.min() - 0.05) < 1e-9
    else:
        assert set(np.unique(terrain.heights)) == {0.0, 0.07}
    assert terrain.height_at(np.zeros((1, 2)))[0] == 0.0  # level start
    scene = build_scene(terrain=config, assets=assets)
    assert scene.model.nhfield == 1
    # The MuJoCo heightfield agrees with the grid the partner model and fall check read.
    data = mujoco.MjData(scene.model)
    mujoco.mj_forward(scene.model, data)
    points = np.array([[2.1, -3.3], [-5.05, 4.4], [7.0, 7.0]])
    expected = terrain.height_at(points)
    for (x, y), h in zip(points, expected):
        geomid = np.array([-1], dtype=np.int32)
        dist = mujoco.mj_ray(scene.model, data, np.array([x, y, 1.0]), np.array([0, 0, -1.0]),
                             None, 1, -1, geomid)
        assert abs((1.0 - dist) - h) < 0.01


def test_unknown_terrain_names_the_options():
    with pytest.raises(ConfigError, match="unknown terrain 'lava'; choose one of flat, rough"):
        TerrainConfig(kind="lava")

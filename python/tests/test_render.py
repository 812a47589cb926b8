"""Rendering from Python: FaceRenderer on ICT-FaceKit with fixture maps, against the C++ conventions."""
import numpy as np
import pytest

import furrow

from conftest import data_path


@pytest.fixture(scope="module")
def ict():
    folder = data_path("ict-facekit/FaceXModel")
    neutral = furrow.read_obj(str(folder / "generic_neutral_mesh.obj"))
    expression = furrow.read_obj(str(folder / "browInnerUp_L.obj"))
    landmarks = furrow.read_vertex_mask(str(folder / "vertex_indices.json"), "idx_to_landmark_verts")
    return neutral, expression, landmarks


def ict_options(landmarks):
    """FaceRendererOptions for ICT-FaceKit at level 0, with its landmarks."""
    options = furrow.FaceRendererOptions()
    options.subdivision_level = 0
    options.uv_materials = ["M_Face"]
    options.landmark_vertices = list(landmarks)
    return options


def test_face_renderer_gives_an_image_and_its_ground_truth(ict):
    neutral, expression, landmarks = ict
    maps = furrow.make_fixture_maps(128, 128, 3)
    renderer = furrow.FaceRenderer(neutral, maps, ict_options(landmarks))
    view = furrow.FaceView()
    view.width = view.height = 48
    ro = furrow.RenderOptions()
    ro.min_samples = ro.max_samples = 4
    env = furrow.Environment.constant(np.array([1.0, 1.0, 1.0], dtype=np.float32))
    out = renderer.render(np.asarray(expression.positions), env, view, ro)
    color = np.asarray(out["color"])
    seg = np.asarray(out["segmentation"])[:, :, 0]
    depth = np.asarray(out["depth"])[:, :, 0]
    assert color.shape == (48, 48, 4)
    assert ((seg != 0) == (depth > 0)).all()
    assert out["landmarks"].shape == (70, 2)
    assert out["landmarks_visible"].sum() >= 60
    assert out["dense"].shape == (neutral.vertex_count(), 2)
    cam = out["camera"]
    assert cam.width == 48 and cam.intrinsics().shape == (3, 3)
    # every visible landmark is on the head
    for (x, y), v in zip(out["landmarks"], out["landmarks_visible"]):
        if v:
            assert seg[int(y), int(x)] != 0
    assert furrow.segment_class_name(4) == "left_eye"
    # the face's parts (docs/regions.md#parts): the nose's tip is nose, the lips lips
    x, y = out["landmarks"][30]
    assert seg[int(y), int(x)] == 2
    assert {10, 11} <= set(np.unique(seg).tolist())
    with pytest.raises(ValueError):
        renderer.render(np.zeros((5, 3), dtype=np.float32), env, view, ro)


def test_bump_changes_the_shading_not_the_geometry(ict):
    """FaceRendererOptions.bump (docs/render.md#bump): the same depth and classes, other normals."""
    neutral, expression, landmarks = ict
    maps = furrow.make_fixture_maps(128, 128, 3)
    view = furrow.FaceView()
    view.width = view.height = 48
    ro = furrow.RenderOptions()
    ro.min_samples = ro.max_samples = 2
    env = furrow.Environment.constant(np.array([1.0, 1.0, 1.0], dtype=np.float32))
    outs = []
    for bump in (False, True):
        options = furrow.FaceRendererOptions()
        options.subdivision_level = 1
        options.uv_materials = ["M_Face"]
        options.landmark_vertices = list(landmarks)
        options.bump = bump
        assert options.bump == bump
        outs.append(furrow.FaceRenderer(neutral, maps, options).render(np.asarray(expression.positions), env, view, ro))
    plain, bumped = outs
    assert np.array_equal(np.asarray(plain["depth"]), np.asarray(bumped["depth"]))
    assert np.array_equal(np.asarray(plain["segmentation"]), np.asarray(bumped["segmentation"]))
    assert not np.array_equal(np.asarray(plain["normals"]), np.asarray(bumped["normals"]))
    assert furrow.FaceRendererOptions().bump, "on by default"
    assert not furrow.FaceRendererOptions().meso.enabled and furrow.FaceRendererOptions().meso.depth_mm == 0.2
    assert plain["subdivision_level"] == bumped["subdivision_level"] == 1
    assert plain["edge_pixels"] == 0.0, "measured only for the automatic level"


def test_the_level_follows_the_image_with_the_bump(ict):
    """With the bump and the automatic level, a small image gets a coarser mesh (docs/render.md#levels)."""
    neutral, expression, landmarks = ict
    maps = furrow.make_fixture_maps(1024, 1024, 3)
    options = furrow.FaceRendererOptions()
    options.uv_materials = ["M_Face"]
    options.landmark_vertices = list(landmarks)
    options.max_auto_level = 2
    renderer = furrow.FaceRenderer(neutral, maps, options)
    assert renderer.subdivision_level() == 2
    ro = furrow.RenderOptions()
    ro.min_samples = ro.max_samples = 1
    env = furrow.Environment.constant(np.array([1.0, 1.0, 1.0], dtype=np.float32))
    levels = []
    for size in (64, 256):
        view = furrow.FaceView()
        view.width = view.height = size
        out = renderer.render(np.asarray(expression.positions), env, view, ro)
        assert out["edge_pixels"] > 0
        assert out["edge_pixels"] / 2 ** out["subdivision_level"] <= options.pixels_per_edge
        levels.append(out["subdivision_level"])
    assert levels == [0, 1]


def test_tension_settings_per_renderer_and_per_frame(ict):
    """The identity's recorded settings go in FaceRendererOptions.tension; a frame may carry its own:
    strength 0 renders as no wrinkles, and pixel_faces name the base face under each pixel."""
    neutral, expression, landmarks = ict
    maps = furrow.make_fixture_maps(128, 128, 3)
    options = furrow.FaceRendererOptions()
    options.subdivision_level = 0
    options.uv_materials = ["M_Face"]
    options.tension = furrow.TensionOptions(strength=8.0)
    assert options.tension.strength == 8.0
    renderer = furrow.FaceRenderer(neutral, maps, options)
    env = furrow.Environment.constant(np.array([1.0, 1.0, 1.0], dtype=np.float32))
    ro = furrow.RenderOptions()
    ro.min_samples = ro.max_samples = 2

    def render(ablation, tension=None):
        view = furrow.FaceView()
        view.width = view.height = 40
        view.ablation = ablation
        view.tension = tension
        return renderer.render(np.asarray(expression.positions), env, view, ro)

    full = render(furrow.Ablation.full)
    none = render(furrow.Ablation.none)
    zero = render(furrow.Ablation.full, furrow.TensionOptions(strength=0.0))
    assert not np.array_equal(np.asarray(full["color"]), np.asarray(none["color"]))
    assert np.array_equal(np.asarray(zero["color"]), np.asarray(none["color"]))
    faces = full["pixel_faces"]
    seg = np.asarray(full["segmentation"])[:, :, 0]
    assert faces.shape == (40, 40)
    assert ((faces >= 0) == (seg != 0)).all()
    assert faces.max() < neutral.face_count()


def test_face_parts_match_the_segmentation_names(ict):
    """furrow.face_parts (docs/regions.md#parts): the nose's landmarks are nose, the lips' their lip."""
    neutral, _, landmarks = ict
    weights, labels = furrow.face_parts(neutral, list(landmarks), ["M_Face"], ["M_BackHead"])
    names = furrow.face_part_names()
    assert list(weights) == names
    assert labels.shape == (neutral.vertex_count(),)
    assert all(names[labels[landmarks[k]]] == "nose" for k in range(27, 36))
    assert names[labels[landmarks[51]]] == "top_lip" and names[labels[landmarks[57]]] == "bottom_lip"
    assert labels[landmarks[36]] == -1
    regions = furrow.face_regions(neutral, list(landmarks), ["M_Face"])
    assert "forehead" in regions and regions["forehead"].shape == (neutral.vertex_count(),)
    with pytest.raises(ValueError, match="landmark vertices given"):
        furrow.face_parts(neutral, [1, 2, 3])


def test_eyes_take_the_identitys_iris(ict):
    """EyeTextureParameters on FaceRendererOptions.eyes and FaceView.eyes (docs/render.md#eyes)."""
    neutral, _, landmarks = ict
    maps = furrow.make_fixture_maps(64, 64, 3)
    options = ict_options(landmarks)
    blue = furrow.EyeTextureParameters()
    blue.iris_melanin = 0.0
    options.eyes = blue
    assert options.eyes.iris_melanin == 0.0
    renderer = furrow.FaceRenderer(neutral, maps, options)
    view = furrow.FaceView()
    view.width = view.height = 96
    view.fill = 2.0
    ro = furrow.RenderOptions()
    ro.min_samples = ro.max_samples = 4
    env = furrow.Environment.constant(np.array([1.0, 1.0, 1.0], dtype=np.float32))

    def iris_colour(out):
        seg = np.asarray(out["segmentation"])[:, :, 0]
        color = np.asarray(out["color"])[:, :, :3]
        eye = (seg == 3) | (seg == 4)
        assert eye.sum() > 50
        return color[eye].mean(axis=0)

    b = iris_colour(renderer.render(np.asarray(neutral.positions), env, view, ro))
    brown = furrow.EyeTextureParameters()
    brown.iris_melanin = 1.0
    view.eyes = brown
    r = iris_colour(renderer.render(np.asarray(neutral.positions), env, view, ro))
    assert b[2] / b[0] > r[2] / r[0] + 0.1, (b, r)
    bad = furrow.EyeTextureParameters()
    bad.pupil = 0.9
    with pytest.raises(ValueError, match="pupil"):
        options.eyes = bad


def test_hair_is_drawn_as_strands_and_labelled(ict):
    """FaceRendererOptions.hair and .groom (docs/hair.md): scalp hair labels its pixels hair (13)."""
    neutral, _, landmarks = ict
    maps = furrow.make_fixture_maps(64, 64, 3)
    options = ict_options(landmarks)
    assert options.hair is False
    options.hair = True
    groom = furrow.GroomOptions()
    groom.scalp.strands = 5000
    groom.scalp.length_mm = 20.0
    groom.scalp.material.eumelanin = 8.0
    groom.lashes = False
    options.groom = groom
    renderer = furrow.FaceRenderer(neutral, maps, options)
    view = furrow.FaceView()
    view.width = view.height = 64
    ro = furrow.RenderOptions()
    ro.min_samples = ro.max_samples = 4
    env = furrow.Environment.constant(np.array([1.0, 1.0, 1.0], dtype=np.float32))
    out = renderer.render(np.asarray(neutral.positions), env, view, ro)
    seg = np.asarray(out["segmentation"])[:, :, 0]
    hair = seg == 13
    assert hair.sum() > 30
    color = np.asarray(out["color"])[:, :, :3]
    assert color[hair].mean() < 0.8 * color[seg == 1].mean(), "black hair (partly covering its pixels) is darker than the skin"
    assert furrow.segment_class_name(13) == "hair"

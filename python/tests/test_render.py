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


def test_face_renderer_gives_an_image_and_its_ground_truth(ict):
    neutral, expression, landmarks = ict
    maps = furrow.make_fixture_maps(128, 128, 3)
    options = furrow.FaceRendererOptions()
    options.subdivision_level = 0
    options.uv_materials = ["M_Face"]
    options.landmark_vertices = list(landmarks)
    renderer = furrow.FaceRenderer(neutral, maps, options)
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
    with pytest.raises(ValueError):
        renderer.render(np.zeros((5, 3), dtype=np.float32), env, view, ro)

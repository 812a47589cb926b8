"""TexelMap (bake, sample), wrinkle synthesis and identities through Python equal `furrow bake` and
`furrow synth` on ICT-FaceKit, and keep the texture-space properties."""
import numpy as np
import pytest

import furrow
from conftest import data_path, run_cli

SIZE = 128


@pytest.fixture(scope="module")
def ict():
    d = data_path("ict-facekit/FaceXModel")
    return d, furrow.read_obj(d / "generic_neutral_mesh.obj"), furrow.read_obj(d / "jawOpen.obj")


@pytest.fixture(scope="module")
def texels(ict):
    _, neutral, _ = ict
    return furrow.TexelMap(neutral, SIZE, SIZE, furrow.TexelMapOptions(materials=["M_Face"]))


def test_bake_equals_cli_bake(ict, texels, tmp_path):
    d, neutral, jaw = ict
    r = furrow.TensionEvaluator(neutral).evaluate(jaw.positions)
    baked = texels.bake(r.w_compress)
    assert isinstance(baked, furrow.ImageF) and baked.color_space == furrow.ColorSpace.data
    a = np.asarray(baked)
    assert a.shape == (SIZE, SIZE, 1)
    assert run_cli("tension", d / "generic_neutral_mesh.obj", d / "jawOpen.obj", "-o", tmp_path / "t.csv").returncode == 0
    run = run_cli("bake", d / "generic_neutral_mesh.obj", tmp_path / "t.csv", "-o", tmp_path / "w.exr",
                  "--column", "w_compress", "--size", SIZE, "--materials", "M_Face")
    assert run.returncode == 0, run.stderr
    cli = furrow.read_image(tmp_path / "w.exr", furrow.ColorSpace.data)
    np.testing.assert_array_equal(a, np.asarray(cli))


def test_bake_interpolates_barycentrically_and_sampling_returns_texels(ict, texels):
    _, neutral, _ = ict
    values = np.ascontiguousarray(neutral.positions[:, :2])  # (#V, 2) float32
    img = np.asarray(texels.bake(values, fill=-7.0))
    cov = texels.coverage
    assert cov.shape == (SIZE, SIZE) and (cov == 1).sum() == texels.covered_texel_count() > 0
    assert np.all(img[cov == 0] == -7.0)
    ys, xs = np.nonzero(cov == 1)
    for y, x in list(zip(ys, xs))[:: max(1, len(ys) // 200)]:
        i = int(y) * SIZE + int(x)
        tri = texels.triangle(i)
        a, b, c = texels.triangle_vertices(tri)
        b1, b2 = texels.b1(i), texels.b2(i)
        expect = (1 - b1 - b2) * values[a] + b1 * values[b] + b2 * values[c]
        np.testing.assert_allclose(img[y, x], expect, rtol=0, atol=1e-5)
    # Sampling at texel centres returns the texel (u = (x+0.5)/W, v = 1-(y+0.5)/H).
    u = (xs + 0.5) / SIZE
    v = 1 - (ys + 0.5) / SIZE
    baked = texels.bake(values)
    s = furrow.sample_bilinear(baked, u, v)
    np.testing.assert_allclose(s, np.asarray(baked)[ys, xs], atol=1e-6)
    one = furrow.sample_bilinear(baked, float(u[0]), float(v[0]))
    assert one.shape == (2,)
    with pytest.raises(ValueError, match=r"\(26719,\) or \(26719, C\)"):
        texels.bake(values[:-1])
    with pytest.raises(ValueError, match="float64"):
        texels.bake(values.astype(np.float64))


def test_synthesis_equals_cli_synth(ict, tmp_path):
    d, neutral, jaw = ict
    ident = tmp_path / "ident"
    run = run_cli("make-fixture-identity", "--mesh", d / "generic_neutral_mesh.obj", "--materials", "M_Face",
                  "--size", SIZE, "-o", ident)
    assert run.returncode == 0, run.stderr
    identity = furrow.load_identity(ident)
    assert identity.neutral_origin == "fixture" and identity.wrinkle_origin == "fixture"
    assert identity.uv_materials == ["M_Face"]
    assert identity.neutral.vertex_count() == neutral.vertex_count()
    options = furrow.SynthesisOptions(texels=furrow.TexelMapOptions(materials=identity.uv_materials))
    synth = furrow.WrinkleSynthesizer(identity.neutral, identity.maps, options)
    frame = synth.synthesize(jaw.positions)
    wc, we = np.asarray(frame.w_compress), np.asarray(frame.w_expand)
    assert wc.shape == (SIZE, SIZE, 1) and wc.max() > 0.2 and we.max() > 0.2
    assert not np.any((wc > 0) & (we > 0))
    assert np.asarray(frame.albedo).shape == (SIZE, SIZE, 3)
    assert frame.albedo.color_space == furrow.ColorSpace.linear

    out = tmp_path / "frame"
    run = run_cli("synth", "--identity", ident, "--expression", d / "jawOpen.obj", "-o", out)
    assert run.returncode == 0, run.stderr
    for name, img in (("w_compress.exr", frame.w_compress), ("w_expand.exr", frame.w_expand),
                      ("displacement.exr", frame.displacement)):
        np.testing.assert_array_equal(np.asarray(img), np.asarray(furrow.read_image(out / name, furrow.ColorSpace.data)),
                                      err_msg=name)

    # Reusing a frame writes into the same buffers; the neutral gives the neutral albedo back.
    reused = furrow.WrinkleFrame()
    synth.synthesize(jaw.positions, furrow.Ablation.full, reused)
    albedo_ptr = np.asarray(reused.albedo).__array_interface__["data"][0]
    synth.synthesize(neutral.positions, out=reused)
    assert np.asarray(reused.albedo).__array_interface__["data"][0] == albedo_ptr
    np.testing.assert_array_equal(np.asarray(reused.albedo), np.asarray(synth.albedo_neutral_linear()))
    none = synth.synthesize(jaw.positions, furrow.Ablation.none)
    np.testing.assert_array_equal(np.asarray(none.albedo), np.asarray(synth.albedo_neutral_linear()))
    with pytest.raises(ValueError, match="float32"):
        synth.synthesize(jaw.positions.astype(np.float64))


def test_fixture_maps_and_image_io(tmp_path):
    maps = furrow.make_fixture_maps(32, 16, seed=3)
    furrow.validate(maps)
    a = np.asarray(maps.albedo_neutral)
    assert a.shape == (16, 32, 3) and maps.albedo_neutral.color_space == furrow.ColorSpace.srgb
    furrow.write_image(tmp_path / "a.png", maps.albedo_neutral, furrow.PixelFormat.uint16)
    back = furrow.read_image(tmp_path / "a.png", furrow.ColorSpace.srgb)
    np.testing.assert_allclose(np.asarray(back), a, atol=0.5 / 65535 + 1e-7)
    furrow.write_image(tmp_path / "d.exr", maps.displacement_compressed, furrow.PixelFormat.float32)
    d = furrow.read_image_float(tmp_path / "d.exr")
    assert d.floating_point
    np.testing.assert_array_equal(np.asarray(d.image), np.asarray(maps.displacement_compressed))
    img8 = furrow.Image8(np.full((2, 3, 3), 200, np.uint8), furrow.ColorSpace.srgb)
    furrow.write_image(tmp_path / "b.png", img8)
    np.testing.assert_array_equal(np.asarray(furrow.read_image8(tmp_path / "b.png")), np.asarray(img8))
    lin = furrow.to_linear(maps.albedo_neutral)
    assert abs(np.asarray(lin)[0, 0, 0] - furrow.srgb_to_linear(float(a[0, 0, 0]))) < 1e-6
    with pytest.raises(ValueError):
        furrow.to_linear(maps.displacement_neutral)
    with pytest.raises(OSError):
        furrow.read_image(tmp_path / "missing.png", furrow.ColorSpace.srgb)
    with pytest.raises(OSError, match="already exists"):
        furrow.write_image(tmp_path / "b.png", img8)

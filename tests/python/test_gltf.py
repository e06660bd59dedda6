"""gc.load_gltf: accessor values against an independent NumPy reading of the files (json +
numpy.frombuffer), the sample models' documented content, 16-bit images, and errors."""

import base64
import json
import math
import os
import struct
import threading
import urllib.parse
import zlib
from pathlib import Path

import gfxcore as gc
import numpy as np
import pytest

DATA = Path(__file__).resolve().parents[1] / "data" / "gltf"

COMPONENT = {5120: np.int8, 5121: np.uint8, 5122: np.int16, 5123: np.uint16, 5125: np.uint32, 5126: np.float32}
WIDTH = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4}


def read_gltf(path):
    """(json, [buffer bytes]) for a .gltf (external or data: buffers) or a .glb."""
    path = Path(path)
    raw = path.read_bytes()
    if raw[:4] == b"glTF":
        (json_len,) = struct.unpack_from("<I", raw, 12)
        doc = json.loads(raw[20:20 + json_len])
        rest = 20 + json_len
        bin_chunk = b""
        if rest < len(raw):
            (bin_len,) = struct.unpack_from("<I", raw, rest)
            bin_chunk = raw[rest + 8:rest + 8 + bin_len]
        buffers = [bin_chunk if "uri" not in b else (path.parent / b["uri"]).read_bytes() for b in doc["buffers"]]
        return doc, buffers
    doc = json.loads(raw)
    buffers = []
    for b in doc["buffers"]:
        uri = b["uri"]
        if uri.startswith("data:"):
            buffers.append(base64.b64decode(uri.split(",", 1)[1]))
        else:
            buffers.append((path.parent / uri).read_bytes())
    return doc, buffers


def np_accessor(doc, buffers, index):
    """An accessor as an (count, width) array of its stored type (no sparse, not normalized)."""
    a = doc["accessors"][index]
    view = doc["bufferViews"][a["bufferView"]]
    dtype = np.dtype(COMPONENT[a["componentType"]]).newbyteorder("<")
    width = WIDTH[a["type"]]
    element = dtype.itemsize * width
    stride = view.get("byteStride", element)
    start = view.get("byteOffset", 0) + a.get("byteOffset", 0)
    data = buffers[view["buffer"]]
    rows = [np.frombuffer(data, dtype, width, start + i * stride) for i in range(a["count"])]
    return np.array(rows).reshape(a["count"], width)


def primitives_in_order(doc):
    """(mesh index, primitive) of each triangle primitive, in the loader's mesh order
    (meshes as first reached from the default scene's nodes, depth first)."""
    seen, out = set(), []
    scene = doc["scenes"][doc.get("scene", 0)]
    stack = list(reversed(scene["nodes"]))
    while stack:
        n = doc["nodes"][stack.pop()]
        m = n.get("mesh")
        if m is not None and m not in seen:
            seen.add(m)
            out += [(m, p) for p in doc["meshes"][m]["primitives"] if p.get("mode", 4) in (4, 5, 6)]
        stack += list(reversed(n.get("children", [])))
    return out


@pytest.mark.parametrize("rel", ["Box/glTF/Box.gltf", "Box/glTF-Embedded/Box.gltf", "Box/glTF-Binary/Box.glb",
                                 "BoxTextured/glTF-Binary/BoxTextured.glb", "OrientationTest/glTF-Binary/OrientationTest.glb",
                                 "AlphaBlendModeTest/glTF-Binary/AlphaBlendModeTest.glb"])
def test_accessors_match_numpy(rel):
    doc, buffers = read_gltf(DATA / rel)
    scene = gc.load_gltf(str(DATA / rel))
    prims = primitives_in_order(doc)
    assert len(scene.meshes) == len(prims)
    for mesh, (_, p) in zip(scene.meshes, prims):
        pos = np_accessor(doc, buffers, p["attributes"]["POSITION"])
        assert mesh["positions"].dtype == np.float32 and mesh["positions"].shape == pos.shape
        np.testing.assert_array_equal(mesh["positions"], pos)
        if "NORMAL" in p["attributes"]:
            np.testing.assert_array_equal(mesh["normals"], np_accessor(doc, buffers, p["attributes"]["NORMAL"]))
        else:
            assert mesh["normals"] is None
        if "TEXCOORD_0" in p["attributes"]:
            np.testing.assert_array_equal(mesh["uv0"], np_accessor(doc, buffers, p["attributes"]["TEXCOORD_0"]))
        idx = np_accessor(doc, buffers, p["indices"]).astype(np.uint32).reshape(-1, 3)
        assert mesh["triangles"].dtype == np.uint32
        np.testing.assert_array_equal(mesh["triangles"], idx)
        assert not mesh["positions"].flags.writeable


def test_box_containers_identical_and_bounds():
    scenes = [gc.load_gltf(str(DATA / r)) for r in ("Box/glTF/Box.gltf", "Box/glTF-Embedded/Box.gltf", "Box/glTF-Binary/Box.glb")]
    for s in scenes:
        assert len(s.meshes) == 1 and s.meshes[0]["triangles"].shape == (12, 3)
        np.testing.assert_array_equal(s.meshes[0]["positions"], scenes[0].meshes[0]["positions"])
        np.testing.assert_allclose(s.bounds(), [[-0.5] * 3, [0.5] * 3], atol=1e-6)
    assert scenes[2].source.endswith("Box.glb")


def test_orientation_matches_json_trs():
    doc, _ = read_gltf(DATA / "OrientationTest/glTF-Binary/OrientationTest.glb")
    scene = gc.load_gltf(str(DATA / "OrientationTest/glTF-Binary/OrientationTest.glb"))
    by_name = {i["name"]: i for i in scene.instances}
    for node in doc["nodes"]:
        m = by_name[node["name"]]["transform"]
        if "matrix" in node:
            np.testing.assert_array_equal(m, np.array(node["matrix"]).reshape(4, 4).T)
            continue
        # Rotation by angle about axis (Rodrigues), independent of the quaternion formula.
        x, y, z, w = node.get("rotation", [0, 0, 0, 1])
        s = math.sqrt(x * x + y * y + z * z)
        angle = 2 * math.atan2(s, w)
        k = np.array([x, y, z]) / s if s > 0 else np.zeros(3)
        K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
        R = np.eye(3) + math.sin(angle) * K + (1 - math.cos(angle)) * K @ K
        ref = np.eye(4)
        ref[:3, :3] = R * np.array(node.get("scale", [1, 1, 1]))
        ref[:3, 3] = node.get("translation", [0, 0, 0])
        np.testing.assert_allclose(m, ref, atol=1e-7)
        assert np.linalg.det(m[:3, :3]) > 0


def test_materials_textures_and_cameras():
    s = gc.load_gltf(str(DATA / "AlphaBlendModeTest/glTF-Binary/AlphaBlendModeTest.glb"))
    mats = {m["name"]: m for m in s.materials}
    assert mats["MatBlend"]["alpha_mode"] == "blend"
    assert mats["MatCutoff25"]["alpha_mode"] == "mask"
    assert mats["MatCutoff25"]["alpha_cutoff"] == pytest.approx(0.25)
    assert mats["MatOpaque"]["alpha_mode"] == "opaque"
    bed = mats["MatBed"]
    assert bed["normal_texture"]["texcoord"] == 0
    tex = s.textures[bed["base_color_texture"]["texture"]]["texture"]
    assert isinstance(tex, gc.Texture) and len(tex.levels) > 1

    s = gc.load_gltf(str(DATA / "TextureSettingsTest/glTF-Binary/TextureSettingsTest.glb"))
    mats = {m["name"]: m for m in s.materials}
    t = s.textures[mats["TextureMirrorMaterialT"]["base_color_texture"]["texture"]]["texture"]
    assert t.wrap == ("repeat", "mirror")

    s = gc.load_gltf(str(DATA / "Cameras/glTF/Cameras.gltf"))
    persp, ortho = s.cameras
    assert persp.yfov == pytest.approx(math.degrees(0.7)) and persp.zfar == 100 and persp.znear == 0.01
    assert ortho.xmag == 1 and ortho.ymag == 1 and ortho.zfar == 100
    np.testing.assert_array_equal(np.asarray(persp.camera_to_world)[:3, 3], [0.5, 0.5, 3.0])


def test_primitive_modes_and_warnings():
    s = gc.load_gltf(str(DATA / "MeshPrimitiveModes/glTF/MeshPrimitiveModes.gltf"))
    assert [m["triangles"].shape[0] for m in s.meshes] == [6, 4, 6]  # 18 / 3, strip of 6, fan of 8
    assert sum("skipped" in w for w in s.warnings) == 4  # points, lines, line loop, line strip
    assert gc.load_gltf(str(DATA / "Box/glTF-Binary/Box.glb")).warnings == []


def test_instancing_and_negative_scale():
    s = gc.load_gltf(str(DATA / "SimpleInstancing/glTF-Binary/SimpleInstancing.glb"))
    assert len(s.instances) == 125 and len(s.meshes) == 1
    s = gc.load_gltf(str(DATA / "NegativeScaleTest/glTF-Binary/NegativeScaleTest.glb"))
    dets = {i["name"]: np.linalg.det(i["transform"][:3, :3]) for i in s.instances}
    assert dets["NegativeScaleFront"] < 0 and dets["ShinyMinus1"] > 0


def png16(path, pixels):
    """Writes an (H, W, C) uint16 array as a 16-bit PNG (C = 1, 2, 3, 4)."""
    h, w, c = pixels.shape
    kind = {1: 0, 2: 4, 3: 2, 4: 6}[c]
    rows = b"".join(b"\x00" + pixels[j].astype(">u2").tobytes() for j in range(h))

    def chunk(tag, body):
        return struct.pack(">I", len(body)) + tag + body + struct.pack(">I", zlib.crc32(tag + body) & 0xFFFFFFFF)

    ihdr = struct.pack(">IIBBBBB", w, h, 16, kind, 0, 0, 0)
    Path(path).write_bytes(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", zlib.compress(rows)) + chunk(b"IEND", b""))


def triangle_gltf(tmp_path, name, extra="", image_uri=None):
    """A one-triangle .gltf with an external .bin; optionally a base color + normal texture."""
    pos = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], np.float32).tobytes()
    uv = np.array([[0, 0], [1, 0], [0, 1]], np.float32).tobytes()
    (tmp_path / f"{name}.bin").write_bytes(pos + uv)
    doc = {
        "asset": {"version": "2.0"}, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "TEXCOORD_0": 1}}]}],
        "buffers": [{"uri": f"{name}.bin", "byteLength": 60}],
        "bufferViews": [{"buffer": 0, "byteLength": 36}, {"buffer": 0, "byteOffset": 36, "byteLength": 24}],
        "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3"},
                      {"bufferView": 1, "componentType": 5126, "count": 3, "type": "VEC2"}],
    }
    if image_uri:
        doc["meshes"][0]["primitives"][0]["material"] = 0
        doc["images"] = [{"uri": image_uri}]
        doc["samplers"] = [{"magFilter": 9728, "minFilter": 9729, "wrapS": 33071, "wrapT": 33648}]
        doc["textures"] = [{"source": 0, "sampler": 0}]
        doc["materials"] = [{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}, "normalTexture": {"index": 0}}]
    text = json.dumps(doc)
    if extra:
        text = text[:-1] + ", " + extra + "}"
    p = tmp_path / f"{name}.gltf"
    p.write_text(text)
    return p


def test_sixteen_bit_png_gives_a_float_texture(tmp_path):
    rng = np.random.default_rng(3)
    px = rng.integers(0, 65536, (5, 6, 3), dtype=np.uint16)
    png16(tmp_path / "deep.png", px)
    s = gc.load_gltf(str(triangle_gltf(tmp_path, "deep", image_uri="deep.png")))
    assert len(s.textures) == 2  # one image, one sampler, two color spaces
    mat = s.materials[0]
    srgb = s.textures[mat["base_color_texture"]["texture"]]
    linear = s.textures[mat["normal_texture"]["texture"]]
    assert srgb["nearest"] and linear["nearest"]  # magFilter NEAREST
    for t in (srgb, linear):
        tex = t["texture"]
        assert (tex.width, tex.height, tex.channels) == (6, 5, 3)
        assert tex.wrap == ("clamp", "mirror")
        assert len(tex.levels) == 1  # minFilter LINEAR: no mipmaps
    v = px.astype(np.float64) / 65535
    np.testing.assert_allclose(linear["texture"].levels[0], v, atol=1e-6)
    decoded = np.where(v <= 0.04045, v / 12.92, ((v + 0.055) / 1.055) ** 2.4)
    np.testing.assert_allclose(srgb["texture"].levels[0], decoded, atol=1e-5)


def test_errors_name_the_file(tmp_path):
    missing = tmp_path / "missing.gltf"
    with pytest.raises(OSError, match="missing.gltf"):
        gc.load_gltf(str(missing))
    bad = tmp_path / "bad.gltf"
    bad.write_text('{"asset": {"version": "2.0"}, "nodes": [')
    with pytest.raises(ValueError, match="bad.gltf"):
        gc.load_gltf(str(bad))
    p = triangle_gltf(tmp_path, "tri")
    (tmp_path / "tri.bin").unlink()
    with pytest.raises(OSError, match="tri.bin"):
        gc.load_gltf(str(p))
    p = triangle_gltf(tmp_path, "req", extra='"extensionsUsed": ["KHR_texture_transform"], '
                                            '"extensionsRequired": ["KHR_texture_transform"]')
    with pytest.raises(ValueError, match="KHR_texture_transform"):
        gc.load_gltf(str(p))
    p = triangle_gltf(tmp_path, "noimg", image_uri="absent.png")
    with pytest.raises(OSError, match="absent.png"):
        gc.load_gltf(str(p))
    assert gc.load_gltf(str(triangle_gltf(tmp_path, "fine"))).meshes[0]["triangles"].shape == (1, 3)


def test_concurrent_loads():
    rel = str(DATA / "BoxTextured/glTF-Binary/BoxTextured.glb")
    results = []

    def work():
        results.append(len(gc.load_gltf(rel).meshes))

    threads = [threading.Thread(target=work) for _ in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert results == [1, 1, 1, 1]


# ---- issue 22: a model reads only files in its folder (or allowed ones), regular files only ----

SECRET_SIZE = 1237  # an odd size, so that an error message giving it away is recognisable


@pytest.fixture
def attack(tmp_path):
    """tmp/secret.bin (a valid triangle buffer followed by padding) above tmp/model/, where
    the crafted models go; tmp/model_evil/ is a sibling whose name starts like the folder."""
    pos = np.array([[7, 7, 7], [8, 7, 7], [7, 8, 7]], np.float32).tobytes()
    uv = np.zeros((3, 2), np.float32).tobytes()
    secret = tmp_path / "secret.bin"
    secret.write_bytes(pos + uv + b"\0" * (SECRET_SIZE - 60))
    model = tmp_path / "model"
    (model / "sub").mkdir(parents=True)
    (tmp_path / "model_evil").mkdir()
    (tmp_path / "model_evil" / "x.bin").write_bytes(secret.read_bytes())
    png16(tmp_path / "secret.png", np.full((2, 2, 3), 5000, np.uint16))
    return tmp_path, model


def buffer_model(model, uri, byte_length=60, name="m"):
    """The one-triangle model whose buffer URI is `uri` (in model/, its own .bin unused)."""
    p = triangle_gltf(model, name)
    doc = json.loads(p.read_text())
    doc["buffers"][0] = {"uri": uri, "byteLength": byte_length}
    p.write_text(json.dumps(doc))
    return p


@pytest.mark.parametrize("uri", ["../secret.bin", "..%2Fsecret.bin", "%2e%2e/secret.bin", "sub/../../secret.bin",
                                 "..%2F..%2F..%2F..%2F..%2F..%2F..%2F..%2Fetc%2Fpasswd", "../model_evil/x.bin",
                                 "ABSOLUTE", "sub%00/../../secret.bin"])
def test_buffer_uris_cannot_leave_the_folder(attack, uri):
    root, model = attack
    if uri == "ABSOLUTE":
        uri = str(root / "secret.bin")
    with pytest.raises(OSError) as e:
        gc.load_gltf(str(buffer_model(model, uri)))
    msg = str(e.value)
    # the URI as tinygltf decodes it, control bytes shown percent-encoded; tinygltf 2.8 and
    # later decode it themselves and hand on only what precedes a NUL ('sub', a folder)
    decoded = urllib.parse.unquote(uri).replace("\0", "%00")
    assert "m.gltf" in msg and (decoded in msg or ("%00" in decoded and "file 'sub'" in msg))
    if not uri.startswith("/"):  # the resolved path outside is not named, nor content read
        assert f"'{root / 'secret.bin'}'" not in msg and "'/etc/passwd'" not in msg and "root:" not in msg


def test_a_wrong_byte_length_does_not_tell_the_size_of_an_outside_file(attack):
    root, model = attack
    for length in (1, SECRET_SIZE + 1):
        with pytest.raises(OSError) as e:
            gc.load_gltf(str(buffer_model(model, "../secret.bin", byte_length=length)))
        assert str(SECRET_SIZE) not in str(e.value)


def test_a_symlink_out_of_the_folder_is_refused(attack):
    root, model = attack
    (model / "link.bin").symlink_to(root / "secret.bin")
    with pytest.raises(OSError, match="link.bin.*outside"):
        gc.load_gltf(str(buffer_model(model, "link.bin", byte_length=SECRET_SIZE)))


def test_no_fallback_to_the_current_directory(attack, monkeypatch):
    root, model = attack
    monkeypatch.chdir(root)  # tinygltf's default callbacks find ./secret.bin here
    with pytest.raises(OSError, match="secret.bin"):
        gc.load_gltf(str(buffer_model(model, "secret.bin", byte_length=SECRET_SIZE)))
    # a model given by a relative path still finds its own files
    assert len(gc.load_gltf(str(triangle_gltf(model, "rel").relative_to(root))).meshes) == 1


def test_an_image_outside_the_folder_is_not_loaded(attack):
    root, model = attack
    with pytest.raises(OSError, match=r"\.\./secret\.png.*outside"):
        gc.load_gltf(str(triangle_gltf(model, "img", image_uri="../secret.png")))
    with pytest.raises(OSError, match="outside"):
        gc.load_gltf(str(triangle_gltf(model, "img2", image_uri=str(root / "secret.png"))))


def test_allow_paths_opens_exactly_the_listed_folders(attack):
    root, model = attack
    p = buffer_model(model, "../secret.bin", byte_length=SECRET_SIZE)
    s = gc.load_gltf(p, allow_paths=[root])
    expected = np.frombuffer((root / "secret.bin").read_bytes()[:36], np.float32).reshape(3, 3)
    np.testing.assert_array_equal(s.meshes[0]["positions"], expected)
    with pytest.raises(OSError, match="outside the model's folder and the allowed folders"):
        gc.load_gltf(p, allow_paths=[root / "model_evil"])
    s = gc.load_gltf(buffer_model(model, "../model_evil/x.bin", byte_length=SECRET_SIZE), allow_paths=[root / "model_evil"])
    np.testing.assert_array_equal(s.meshes[0]["positions"], expected)
    img = triangle_gltf(model, "img", image_uri="../secret.png")
    assert len(gc.load_gltf(img, allow_paths=[str(root)]).textures) == 2
    with pytest.raises(ValueError, match="no_such_folder"):
        gc.load_gltf(p, allow_paths=[root / "no_such_folder"])
    with pytest.raises(TypeError, match="list of folders"):  # not its characters, "/" among them
        gc.load_gltf(p, allow_paths=str(root))


def test_only_regular_files_are_read(attack):
    root, model = attack
    os.mkfifo(model / "fifo.bin")
    for uri in ("fifo.bin", "sub"):
        with pytest.raises(OSError, match=f"{uri}.*(not a regular file|it is a folder)"):
            gc.load_gltf(str(buffer_model(model, uri)))
    with pytest.raises(OSError, match="zero.*not a regular file"):
        gc.load_gltf(str(buffer_model(model, "/dev/zero")), allow_paths=["/dev"])
    for target in ("/dev/zero", str(model / "fifo.bin"), str(model)):
        with pytest.raises(OSError, match="not a regular file|it is a folder"):
            gc.load_gltf(target)


def test_a_huge_sparse_buffer_file_is_refused_from_its_size(attack):
    root, model = attack
    with open(model / "huge.bin", "wb") as f:
        f.truncate(1 << 40)  # 1 TiB, no disk used: read whole, it would exhaust memory
    with pytest.raises(OSError, match="huge.bin.*larger than the limit"):
        gc.load_gltf(str(buffer_model(model, "huge.bin")))


# ---- issue 22: parser limits and the decode budget ----


def glb_bytes(doc, binary):
    """A GLB of a JSON document and a BIN chunk (both padded to 4 bytes)."""
    text = json.dumps(doc).encode()
    text += b" " * (-len(text) % 4)
    binary += b"\0" * (-len(binary) % 4)
    chunks = struct.pack("<I4s", len(text), b"JSON") + text + struct.pack("<I4s", len(binary), b"BIN\0") + binary
    return struct.pack("<4sII", b"glTF", 2, 12 + len(chunks)) + chunks


def triangle_doc_and_bin():
    pos = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], np.float32)
    doc = {"asset": {"version": "2.0"}, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
           "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}], "buffers": [{"byteLength": 36}],
           "bufferViews": [{"buffer": 0, "byteLength": 36}],
           "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3"}]}
    return doc, pos


def nested(depth):
    return "[" * depth + "]" * depth


def test_deeply_nested_json_is_refused_before_parsing(tmp_path):
    doc, pos = triangle_doc_and_bin()
    p = tmp_path / "deep.gltf"
    for depth, ok in ((20000, False), (62, True)):  # the document's own two levels plus extras
        text = json.dumps(doc)[:-1] + ', "extras": ' + nested(depth) + "}"
        text = text.replace('{"byteLength": 36}', '{"byteLength": 36, "uri": "data:application/octet-stream;base64,'
                            + base64.b64encode(pos.tobytes()).decode() + '"}')
        p.write_text(text)
        if ok:
            assert len(gc.load_gltf(p).meshes) == 1
        else:
            with pytest.raises(ValueError, match="deep.gltf.*nested deeper than 64"):
                gc.load_gltf(p)
    # in a GLB's JSON chunk, and inside a string nesting is text, not structure
    doc["extras"] = {"deep": "[" * 20000}
    (tmp_path / "s.glb").write_bytes(glb_bytes(doc, pos.tobytes()))
    assert len(gc.load_gltf(tmp_path / "s.glb").meshes) == 1
    raw = glb_bytes(doc, pos.tobytes()).replace(b'"' + b"[" * 20000 + b'"', b" " + b"[" * 10000 + b"]" * 10000 + b" ")
    (tmp_path / "d.glb").write_bytes(raw)
    with pytest.raises(ValueError, match="nested deeper"):
        gc.load_gltf(tmp_path / "d.glb")


def test_glb_chunks_may_not_run_past_the_file(tmp_path):
    doc, pos = triangle_doc_and_bin()
    good = glb_bytes(doc, pos.tobytes())
    (tmp_path / "ok.glb").write_bytes(good)
    np.testing.assert_array_equal(gc.load_gltf(tmp_path / "ok.glb").meshes[0]["positions"], pos)
    bin_at = 12 + 8 + struct.unpack_from("<I", good, 12)[0]
    for name, at, value in (("bin", bin_at, 36 + 8), ("json", 12, len(good)), ("length", 8, len(good) + 8)):
        raw = bytearray(good)
        struct.pack_into("<I", raw, at, value)
        (tmp_path / f"{name}.glb").write_bytes(bytes(raw))
        with pytest.raises(ValueError, match=f"{name}.glb.*(past the end|the file has)"):
            gc.load_gltf(tmp_path / f"{name}.glb")


def tiny_bomb(meshes=0, instances=0):
    """Under 1 KB: meshes (or GPU instances) that all reference one accessor of 2^26 zeros."""
    doc = {"asset": {"version": "2.0"}, "accessors": [{"componentType": 5126, "count": 1 << 26, "type": "VEC3"}],
           "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]} for _ in range(max(meshes, 1))]}
    doc["nodes"] = [{"mesh": i} for i in range(meshes)]
    if instances:
        doc["accessors"].append({"componentType": 5126, "count": 3, "type": "VEC3"})
        doc["meshes"][0]["primitives"][0]["attributes"]["POSITION"] = 1
        doc["extensionsUsed"] = ["EXT_mesh_gpu_instancing"]
        doc["nodes"] = [{"mesh": 0, "extensions": {"EXT_mesh_gpu_instancing": {"attributes": {"TRANSLATION": 0}}}}
                        for _ in range(instances)]
    doc["scenes"] = [{"nodes": list(range(len(doc["nodes"])))}]
    return json.dumps(doc)


@pytest.mark.parametrize("kind", ["meshes", "instances"])
def test_a_tiny_file_cannot_make_the_loader_allocate_gigabytes(tmp_path, kind):
    p = tmp_path / "bomb.gltf"
    p.write_text(tiny_bomb(meshes=5) if kind == "meshes" else tiny_bomb(instances=5))
    assert p.stat().st_size < 1024
    with pytest.raises(ValueError, match="bomb.gltf.*decode budget"):
        gc.load_gltf(p)


# ---- issue 22: what the API refuses, the loader refuses too ----


def with_material(tmp_path, name, extensions):
    doc, pos = triangle_doc_and_bin()
    doc["buffers"][0]["uri"] = "data:application/octet-stream;base64," + base64.b64encode(pos.tobytes()).decode()
    doc["materials"] = [{"name": "glass", "extensions": extensions}]
    doc["meshes"][0]["primitives"][0]["material"] = 0
    doc["extensionsUsed"] = list(extensions)
    p = tmp_path / f"{name}.gltf"
    p.write_text(json.dumps(doc))
    return p


@pytest.mark.parametrize("ior", [-5.0, 0.0, 0.5])
def test_an_ior_the_api_refuses_is_refused_by_the_loader(tmp_path, ior):
    ext = {"KHR_materials_transmission": {"transmissionFactor": 1.0}, "KHR_materials_ior": {"ior": ior}}
    with pytest.raises(ValueError, match=r"glass.*ior must be finite and >= 1"):
        gc.load_gltf(with_material(tmp_path, "ior", ext))
    with pytest.raises(ValueError, match="ior must be finite and >= 1"):
        gc.RenderScene().add_material(transmission=1.0, ior=ior)
    ext["KHR_materials_ior"]["ior"] = 1.33
    assert gc.load_gltf(with_material(tmp_path, "water", ext)).materials[0]["ior"] == pytest.approx(1.33)
    ext = {"KHR_materials_transmission": {"transmissionFactor": 1.5}}
    with pytest.raises(ValueError, match=r"transmission must be in \[0, 1\]"):
        gc.load_gltf(with_material(tmp_path, "trans", ext))


def test_a_sparse_byte_offset_past_an_int_is_refused(tmp_path):
    doc, pos = triangle_doc_and_bin()
    raw = pos.tobytes() + np.array([1], np.uint32).tobytes() + np.array([7, 8, 9], np.float32).tobytes()
    doc["buffers"][0] = {"byteLength": len(raw),
                         "uri": "data:application/octet-stream;base64," + base64.b64encode(raw).decode()}
    doc["bufferViews"].append({"buffer": 0, "byteOffset": 36, "byteLength": 16})
    sparse = {"count": 1, "indices": {"bufferView": 1, "componentType": 5125},
              "values": {"bufferView": 1, "byteOffset": 4}}
    doc["accessors"][0]["sparse"] = sparse
    p = tmp_path / "sparse.gltf"
    p.write_text(json.dumps(doc))
    np.testing.assert_array_equal(gc.load_gltf(p).meshes[0]["positions"][1], [7, 8, 9])  # the control
    for where in ("indices", "values"):
        for offset in (2**40, 2**32, -1, 2**31):
            sparse[where]["byteOffset"] = offset
            p.write_text(json.dumps(doc))
            with pytest.raises(ValueError, match=f"sparse.gltf.*sparse {where} byteOffset"):
                gc.load_gltf(p)
        sparse[where]["byteOffset"] = 0 if where == "indices" else 4
    # a key spelt with an escape is the same key to the JSON parser
    p.write_text(json.dumps(doc).replace('"values": {"bufferView": 1, "byteOffset": 4}',
                                         '"values": {"bufferView": 1, "byte\\u004fffset": 1099511627776}'))
    with pytest.raises(ValueError, match="byteOffset"):
        gc.load_gltf(p)


def test_a_node_cycle_without_a_root_is_an_error(tmp_path):
    p = tmp_path / "cycle.gltf"
    p.write_text(json.dumps({"asset": {"version": "2.0"}, "nodes": [{"children": [1]}, {"children": [0]}]}))
    with pytest.raises(ValueError, match="cycle.gltf.*no root node.*cycle"):
        gc.load_gltf(p)
    # a root, and beside it a cycle no root reaches
    p.write_text(json.dumps({"asset": {"version": "2.0"},
                             "nodes": [{}, {"children": [2]}, {"children": [1]}]}))
    with pytest.raises(ValueError, match="node 1 is on a cycle"):
        gc.load_gltf(p)


def test_a_buffer_file_larger_than_its_byte_length_is_refused_before_reading(attack):
    root, model = attack
    (model / "big.bin").write_bytes(b"\0" * (1 << 20))  # 1 MiB: well inside the 4 GiB total
    for uri in ("big.bin", "b%69g.bin"):  # the limit follows the URI as tinygltf decodes it
        with pytest.raises(OSError, match=f"big.bin': is larger than the limit of {60 + 4096} bytes"):
            gc.load_gltf(str(buffer_model(model, uri)))
    (model / "padded.bin").write_bytes(b"\0" * (60 + 4096))  # within the padding: tinygltf's exact check
    with pytest.raises(OSError, match="padded.bin': its size is not the byteLength"):
        gc.load_gltf(str(buffer_model(model, "padded.bin")))

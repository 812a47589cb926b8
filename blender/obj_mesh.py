"""The OBJ reading the Blender add-on's test and benchmarks share: positions (`v` lines, in file order) and faces (the
vertex index of each corner of `f` lines, 0-based; `v/vt/vn` corners keep their `v`), as lists for
`bpy.types.Mesh.from_pydata`."""


def read_obj(path):
    verts, faces = [], []
    for line in open(path):
        if line.startswith("v "):
            verts.append(tuple(float(x) for x in line.split()[1:4]))
        elif line.startswith("f "):
            faces.append([int(c.split("/")[0]) - 1 for c in line.split()[1:]])
    return verts, faces

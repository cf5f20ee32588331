"""Writing generated tables into committed markdown, shared by the figure scripts. Stdlib only."""


def write_between_markers(path, begin, end, text):
    """Replaces what stands between the lines `begin` and `end` of the file at path with text."""
    with open(path) as f:
        doc = f.read()
    a, b = doc.index(begin) + len(begin), doc.index(end)
    with open(path, "w") as f:
        f.write(doc[:a] + "\n" + text + doc[b:])

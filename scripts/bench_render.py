#!/usr/bin/env python3
"""Write the renderer benchmark scene: a field of deforming-flag-like grids
(one OBJ object each, a frozen wave) over a ground quad. Deterministic."""
import math, sys

def main():
    out = sys.argv[1]
    flags = int(sys.argv[2]) if len(sys.argv) > 2 else 100
    res = int(sys.argv[3]) if len(sys.argv) > 3 else 14  # quads per side -> 2*res^2 triangles
    lines, base = [], 1
    cols = int(math.ceil(math.sqrt(flags)))
    for f in range(flags):
        cx, cz = (f % cols - (cols - 1) / 2) * 3.0, (f // cols) * 3.0
        phase = f * 0.7
        lines.append(f"o flag{f:04d}")
        for j in range(res + 1):
            for i in range(res + 1):
                u, v = i / res, j / res
                x = cx - 1 + 2 * u
                y = 0.5 + 1.5 * v
                z = cz + 0.25 * u * math.sin(6 * u + 2 * v + phase)
                lines.append(f"v {x:.5f} {y:.5f} {z:.5f}")
        for j in range(res):
            for i in range(res):
                a = base + j * (res + 1) + i
                b, c, d = a + 1, a + res + 2, a + res + 1
                lines.append(f"f {a} {b} {c}")
                lines.append(f"f {a} {c} {d}")
        base += (res + 1) ** 2
    lines.append("o ground")
    s = 200
    for x, z in ((-s, -s), (-s, s), (s, s), (s, -s)):
        lines.append(f"v {x} 0 {z}")
    lines.append(f"f {base} {base + 1} {base + 2}")
    lines.append(f"f {base} {base + 2} {base + 3}")
    with open(out, "w") as fh:
        fh.write("\n".join(lines) + "\n")

if __name__ == "__main__":
    main()

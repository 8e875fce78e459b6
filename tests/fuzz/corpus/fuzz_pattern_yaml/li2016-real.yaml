# The paper's real-data pattern (Li et al. 2016, Sec. 4.2): w = 24 cm, h = 4 cm, n = 3, on A4 landscape.
# Pattern coordinates in metres, Z = 0 on the sheet; markers are X-corners (docs/architecture.md).
name: li2016-real
units: metre
triangles:
  width: 0.24
  height: 0.04
  count: 3
markers:
  size: 0.008
  centres:
    - {id: 0, x: -0.012, y: -0.012}
    - {id: 1, x: 0.252, y: -0.012}
    - {id: 2, x: -0.012, y: 0.06}
    - {id: 3, x: 0.252, y: 0.06}
    - {id: 4, x: -0.012, y: 0.132}
    - {id: 5, x: 0.252, y: 0.132}
sheet:
  width: 0.297
  height: 0.21
  origin: [0.0285, 0.055]

name: rotational_triangle_smoke
extends: rotational_triangle.yaml
duration: 30

name: rotational_square_smoke
extends: rotational_square.yaml
duration: 30

name: rotational_infinite_smoke
extends: rotational_infinite.yaml
duration: 30

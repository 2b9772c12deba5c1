name: driving_case4_smoke
extends: driving_case4.yaml
duration: 30

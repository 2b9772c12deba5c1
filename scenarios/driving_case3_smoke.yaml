name: driving_case3_smoke
extends: driving_case3.yaml
duration: 30

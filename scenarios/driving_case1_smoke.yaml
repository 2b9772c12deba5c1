name: driving_case1_smoke
extends: driving_case1.yaml
duration: 30

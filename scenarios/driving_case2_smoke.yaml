name: driving_case2_smoke
extends: driving_case2.yaml
duration: 30

name: driving_case5_smoke
extends: driving_case5.yaml
duration: 30

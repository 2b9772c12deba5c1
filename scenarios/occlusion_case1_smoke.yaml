name: occlusion_case1_smoke
extends: occlusion_case1.yaml
duration: 30

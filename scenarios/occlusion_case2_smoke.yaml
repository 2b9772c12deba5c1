name: occlusion_case2_smoke
extends: occlusion_case2.yaml
duration: 30

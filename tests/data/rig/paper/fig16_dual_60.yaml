description: Rig figure 16, smooth.
extends: ../dual_drive.yaml
overrides: {command.speed: 60 mm/s}

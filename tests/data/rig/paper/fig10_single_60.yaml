description: Rig figure 10, smooth.
extends: ../single_drive.yaml
overrides: {command.speed: 60 mm/s}

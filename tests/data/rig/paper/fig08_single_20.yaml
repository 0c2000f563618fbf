description: Rig figure 8, creeping.
extends: ../single_drive.yaml
overrides: {command.speed: 20 mm/s}

description: Rig figure 20, sine.
extends: ../dual_drive.yaml
overrides: {command.shape: sine, command.speed: 50 mm/s, command.period: 4 s}

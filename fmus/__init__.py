"""The FMU bridge: export of blocks and diagrams as FMUs, import of FMUs as diagram nodes."""

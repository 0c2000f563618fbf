"""crawlerfeed: co-simulation of the crawler guide rail dual drive micro feed servo system."""

__version__ = "0.1.0"

"""The block library: one module per physical block of the paper's Figure 7, plus generic
blocks (sources, math, linear systems, mechanics, control). Modules are discovered by
``crawlerfeed.registry``; adding a module here adds its block types to the registry."""

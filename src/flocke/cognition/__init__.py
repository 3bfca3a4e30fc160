"""The 15-step cognitive loop of paper §3.7 (docs/cognition.md).

`loop.CognitiveLoop` composes the enabled steps for a brain; `pipeline.Pipeline` runs them in
order over one `state.CognitiveState` per tick; each step is a module of its own (`sense`,
`body_schema`, `world_model`, `emotions`, `memory`, `drives`, `workspace`, `metacognition`,
`consistency`, `reward`, `learning`, `synaptogenesis`, `hebbian`, `dream`, `neuromodulation`),
PCI is measured by `pci`, and every access to the spiking network's internals is in
`substrate`.
"""

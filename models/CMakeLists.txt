# models/: safetensors container, the device model file, the GR00T N1.6 head graph with the spatial MLP,
# memory planning and pointact-convert. Filled by the models issue; nothing is built here yet.

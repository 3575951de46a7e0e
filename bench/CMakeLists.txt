# bench/: throughput benchmarks and the simulated rig (camera, VLM, backbone, arm). Filled by the
# bench and rig issues; nothing is built here yet.

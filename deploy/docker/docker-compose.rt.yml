# A real-time budget for each side's cgroup, for hosts where the engine has one to give: cgroup v1
# with real-time group scheduling (CONFIG_RT_GROUP_SCHED; /sys/fs/cgroup/cpu/cpu.rt_runtime_us
# exists) and an engine started with --cpu-rt-runtime (deploy/docker/engine.sh starts it so).
# There a container's cgroup gets a real-time runtime of 0 unless told otherwise, and SCHED_FIFO
# fails with EPERM whatever its capabilities. Elsewhere (cgroup v2, or an engine without the
# budget) this file makes `up` fail: deploy/compose-demo.sh adds it only when
# `deploy/docker/engine.sh rt-probe` says `rt-runtime N`.
#
#   docker-compose -f deploy/docker/docker-compose.yml -f deploy/docker/docker-compose.rt.yml up
#
# TELEOP_RT_RUNTIME_US: microseconds of SCHED_FIFO time per 1 s period for each side (default
# 200000; the control thread needs a few per cent of one core).
services:
  master:
    cpu_rt_runtime: ${TELEOP_RT_RUNTIME_US:-200000}us
  slave:
    cpu_rt_runtime: ${TELEOP_RT_RUNTIME_US:-200000}us

#!/bin/sh
# init (PID 1) of the user-mode Linux kernel that runs dexphase's CAN integration tests.
# The host's / is the read-only root (hostfs); the job folder given on the kernel command
# line (dexphase_job=DIR) is mounted read-write. Loads the CAN modules, creates vcan0
# (CAN FD, mtu 72), vcan1 (classic, mtu 16) and vcan2 (CAN FD), runs DIR/job.sh, writes its exit status
# to DIR/status and powers off. The kernel's own exit status means nothing: the host reads
# DIR/status.
export PATH=/usr/sbin:/usr/bin:/sbin:/bin
mount -t proc proc /proc
mount -t sysfs sys /sys
mount -t tmpfs tmpfs /tmp
mount -t tmpfs tmpfs /run 2>/dev/null
mount -t tmpfs tmpfs /dev/shm 2>/dev/null
stty -onlcr 2>/dev/null
JOB="$dexphase_job"
if [ -z "$JOB" ]; then
  echo "can_uml_init: no dexphase_job= on the kernel command line"
  busybox poweroff -f
fi
mount -t hostfs -o "$JOB" none "$JOB" || { echo "can_uml_init: cannot mount $JOB"; busybox poweroff -f; }
log="$JOB/setup.log"
: > "$log"
setup_ok=1
M=/usr/lib/uml/modules/$(uname -r)/kernel
for m in net/can/can.ko net/can/can-raw.ko net/can/can-bcm.ko net/can/can-gw.ko \
         drivers/net/can/dev/can-dev.ko drivers/net/can/vcan.ko drivers/net/can/vxcan.ko; do
  busybox insmod "$M/$m" >> "$log" 2>&1 || { echo "insmod $m failed" >> "$log"; setup_ok=0; }
done
ip link add dev vcan0 type vcan >> "$log" 2>&1 && ip link set vcan0 mtu 72 >> "$log" 2>&1 &&
  ip link set vcan0 up >> "$log" 2>&1 || { echo "vcan0 (CAN FD) set-up failed" >> "$log"; setup_ok=0; }
ip link add dev vcan1 type vcan >> "$log" 2>&1 && ip link set vcan1 mtu 16 >> "$log" 2>&1 &&
  ip link set vcan1 up >> "$log" 2>&1 || { echo "vcan1 (classic) set-up failed" >> "$log"; setup_ok=0; }
# a second CAN FD bus: the suites' second job slot (a bus per case)
ip link add dev vcan2 type vcan >> "$log" 2>&1 && ip link set vcan2 mtu 72 >> "$log" 2>&1 &&
  ip link set vcan2 up >> "$log" 2>&1 || { echo "vcan2 (CAN FD) set-up failed" >> "$log"; setup_ok=0; }
ip -d link show >> "$log" 2>&1
if [ "$setup_ok" = 1 ]; then
  cd "$JOB"
  DEXPHASE_CAN_FD_IFACE=vcan0 DEXPHASE_CAN_FD_IFACE2=vcan2 DEXPHASE_CAN_CLASSIC_IFACE=vcan1 DEXPHASE_IN_UML=1 HOME=/tmp \
    sh "$JOB/job.sh" > "$JOB/job.log" 2>&1
  echo "$?" > "$JOB/status.tmp"
else
  echo "setup-failed" > "$JOB/status.tmp"
fi
sync
mv "$JOB/status.tmp" "$JOB/status"
sync
busybox poweroff -f

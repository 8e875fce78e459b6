#!/bin/busybox sh
# /init of the test guest (see run_vm_tests.sh): loads vivid and gpio-sim, creates the simulated
# GPIO chip, runs the test binary from the read-only host root, writes results to the share.
/bin/busybox --install -s /bin
mount -t proc proc /proc; mount -t sysfs sys /sys; mount -t devtmpfs dev /dev; mount -t tmpfs tmp /tmp
arg() { sed -n "s/.*$1=\([^ ]*\).*/\1/p" /proc/cmdline; }
SHARE=$(arg lscal_share); TEST=$(arg lscal_test)
echo "GUEST: kernel $(uname -r), up $(cut -d' ' -f1 /proc/uptime) s"
modprobe configfs && mount -t configfs none /sys/kernel/config
modprobe virtio_pci; modprobe 9pnet_virtio; modprobe 9p
mount -t 9p -o trans=virtio,version=9p2000.L,ro,msize=512000,cache=loose hostroot /host || echo "GUEST: no host root"
mount -t 9p -o trans=virtio,version=9p2000.L,msize=512000 work "/host$SHARE" || echo "GUEST: no results share"
for d in proc sys dev; do mount --bind /$d /host/$d; done
mount -t tmpfs tmp /host/run

modprobe vivid n_devs=1 node_types=0x1 input_types=0x1 || echo "GUEST: vivid failed to load"
modprobe gpio-sim || echo "GUEST: gpio-sim failed to load"
C=/sys/kernel/config/gpio-sim/lscal
mkdir -p $C/bank0 && echo 8 > $C/bank0/num_lines
mkdir -p $C/bank0/line3 && echo LSCAL_LED > $C/bank0/line3/name
echo 1 > $C/live
SYSFS=/sys/devices/platform/$(cat $C/dev_name)/$(cat $C/bank0/chip_name)
echo "GUEST: devices $(ls /dev/video* /dev/gpiochip* | tr '\n' ' ') sysfs $SYSFS, up $(cut -d' ' -f1 /proc/uptime) s"

chroot /host /usr/bin/env LSCAL_VM_GUEST=1 LSCAL_GPIO_SIM_SYSFS=$SYSFS "$TEST" \
  --gtest_output=xml:$SHARE/results.xml > /host$SHARE/test.log 2>&1
rc=$?
echo $rc > /host$SHARE/exit_code
echo "GUEST: test exit code $rc, up $(cut -d' ' -f1 /proc/uptime) s"
sync
poweroff -f

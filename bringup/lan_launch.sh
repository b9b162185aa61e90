#!/usr/bin/env bash
# One machine of a two-machine deployment: sets the DDS environment for a LAN (domain, the
# interface to use, unicast peers where multicast does not pass) and runs `endoscan launch` on
# its launch file from the repository root. bringup/host_pc.sh and bringup/mosaic_pc.sh call
# this with their file; docs/deployment.md says what to choose and which UDP ports to open.
set -euo pipefail

usage() {
  cat <<USAGE
usage: $(basename "$0") [--domain ID] [--interface ADDR] [--peer ADDR]... [--transport udp|shm+udp]
                     [--launch FILE]
  --domain ID        ROS_DOMAIN_ID, 0-232; the same on both machines (default: \$ROS_DOMAIN_ID, else 0)
  --interface ADDR   this machine's IPv4 address on the LAN between the two PCs; DDS uses no other
                     (ENDOSCAN_INTERFACES; default: \$ENDOSCAN_INTERFACES, else every interface)
  --peer ADDR        the other PC's IPv4 address, for networks without multicast; repeatable
                     (ROS_STATIC_PEERS; default: \$ROS_STATIC_PEERS, else multicast discovery)
  --transport KIND   udp: everything over UDP (default: \$ENDOSCAN_TRANSPORT, else udp);
                     shm+udp: shared memory between this machine's own processes as well
  --launch FILE      the launch file (default: set by host_pc.sh / mosaic_pc.sh)
The endoscan executable is \$ENDOSCAN_EXE, else build/bin/endoscan of this checkout.
USAGE
}

fail() { echo "$(basename "$0"): $*" >&2; exit 2; }

is_ipv4() { [[ "$1" =~ ^([0-9]{1,3})\.([0-9]{1,3})\.([0-9]{1,3})\.([0-9]{1,3})$ ]]; }

repo=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
domain=${ROS_DOMAIN_ID:-0}
interface=${ENDOSCAN_INTERFACES:-}
peers=${ROS_STATIC_PEERS:-}
transport=${ENDOSCAN_TRANSPORT:-udp}
launch_file=""
peers_from_arguments=""

while [[ $# -gt 0 ]]; do
  case "$1" in
    --domain) domain=${2:?--domain needs a value}; shift 2 ;;
    --interface) interface=${2:?--interface needs a value}; shift 2 ;;
    --peer) peers_from_arguments+="${peers_from_arguments:+;}${2:?--peer needs a value}"; shift 2 ;;
    --transport) transport=${2:?--transport needs a value}; shift 2 ;;
    --launch) launch_file=${2:?--launch needs a value}; shift 2 ;;
    -h|--help) usage; exit 0 ;;
    *) usage >&2; fail "unknown argument '$1'" ;;
  esac
done
[[ -n "$peers_from_arguments" ]] && peers=$peers_from_arguments

[[ -n "$launch_file" ]] || fail "--launch FILE is required (or start host_pc.sh / mosaic_pc.sh)"
[[ -f "$launch_file" ]] || fail "launch file '$launch_file' does not exist"
launch_file=$(cd "$(dirname "$launch_file")" && pwd)/$(basename "$launch_file")
[[ "$domain" =~ ^[0-9]+$ && "$domain" -le 232 ]] || fail "--domain '$domain' is not an integer in 0-232"
case "$transport" in udp|shm+udp) ;; *) fail "--transport '$transport' is neither udp nor shm+udp" ;; esac
if [[ -n "$interface" ]]; then
  is_ipv4 "$interface" || fail "--interface '$interface' is not an IPv4 address"
  # A typo here would leave DDS without a usable interface and the launch silent.
  if command -v ip > /dev/null && ! ip -4 -o addr show | grep -qF " $interface/"; then
    fail "--interface $interface is not an address of this machine (ip -4 addr shows: $(ip -4 -o addr show |
      awk '{print $4}' | tr '\n' ' '))"
  fi
fi
IFS=';' read -r -a peer_list <<< "$peers"
for peer in "${peer_list[@]}"; do
  is_ipv4 "$peer" || fail "peer '$peer' is not an IPv4 address"
done

# Not fatal: a clean LAN works without them, a lossy one does not (docs/deployment.md).
warn_kernel_settings() {
  local reassembly_s rmem_bytes
  reassembly_s=$(cat /proc/sys/net/ipv4/ipfrag_time 2> /dev/null || echo 0)
  rmem_bytes=$(cat /proc/sys/net/core/rmem_max 2> /dev/null || echo 4194304)
  if [[ "$reassembly_s" -gt 3 ]]; then
    echo "$(basename "$0"): note: net.ipv4.ipfrag_time is ${reassembly_s} s; on a lossy link the pCLE and camera" \
         "images stall until it is 1 s and ipfrag_high_thresh 128 MiB (docs/deployment.md)" >&2
  fi
  if [[ "$rmem_bytes" -lt 4194304 ]]; then
    echo "$(basename "$0"): note: net.core.rmem_max is ${rmem_bytes} bytes, below the 4 MiB socket buffers DDS" \
         "asks for; image bursts may be dropped (docs/deployment.md)" >&2
  fi
}
warn_kernel_settings

exe=${ENDOSCAN_EXE:-$repo/build/bin/endoscan}
[[ -x "$exe" ]] || fail "$exe is not built: run cmake --preset default && cmake --build --preset default"

# ROS's localhost-only settings would keep every packet on this machine.
unset ROS_LOCALHOST_ONLY ROS_AUTOMATIC_DISCOVERY_RANGE
export ROS_DOMAIN_ID=$domain ENDOSCAN_TRANSPORT=$transport
if [[ -n "$interface" ]]; then export ENDOSCAN_INTERFACES=$interface; else unset ENDOSCAN_INTERFACES; fi
if [[ -n "$peers" ]]; then export ROS_STATIC_PEERS=$peers; else unset ROS_STATIC_PEERS; fi
echo "$(basename "$0"): $(basename "$launch_file") on domain $domain, transport $transport," \
     "interface ${interface:-any}, peers ${peers:-none (multicast discovery)}" >&2
cd "$repo"  # relative save_dir / export_dir land in the checkout, as with tools/run.sh
exec "$exe" launch "$launch_file"

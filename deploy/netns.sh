#!/usr/bin/env bash
# Network namespaces for a team on "several hosts" on one machine: every agent in a namespace of its own,
# joined by a Linux bridge that lives in a namespace of its own (the host's interfaces are never touched).
# Addresses come from 10.77.<net>.0/24, which exists only on that bridge; the namespaces have no route out.
#
#   deploy/netns.sh up PREFIX N      namespaces PREFIX-br (bridge), PREFIX-fc (fusion center, .10) and
#                                    PREFIX-a1..PREFIX-aN (agent i at 10.77.<net>.(10+i))
#   deploy/netns.sh down PREFIX      deletes every namespace whose name starts with PREFIX-
#   deploy/netns.sh addr PREFIX I    prints agent I's address (I = 0: the fusion center)
# Needs root (ip netns). Idempotent: `up` first removes what a previous run with PREFIX left.
set -euo pipefail

net_of() { echo $(( $(echo -n "$1" | cksum | cut -d' ' -f1) % 200 + 20 )); }
addr() { local prefix=$1 i=$2; echo "10.77.$(net_of "$prefix").$((10 + i))"; }

down() {
  local prefix=$1
  for ns in $(ip netns list 2>/dev/null | awk '{print $1}' | grep "^${prefix}-" || true); do
    ip netns pids "$ns" 2>/dev/null | xargs -r kill -9 2>/dev/null || true
    ip netns del "$ns" 2>/dev/null || true
  done
}

up() {
  local prefix=$1 n=$2
  down "$prefix"
  trap 'down "$prefix"' ERR
  local br="${prefix}-br"
  ip netns add "$br"
  ip -n "$br" link add br0 type bridge
  ip -n "$br" link set br0 up
  ip -n "$br" link set lo up
  for i in $(seq 0 "$n"); do
    local ns="${prefix}-a$i"
    [[ $i -eq 0 ]] && ns="${prefix}-fc"
    ip netns add "$ns"
    ip -n "$ns" link set lo up
    # veth pair: "eth0" inside the host namespace, "p<i>" on the bridge
    ip link add "cn${i}x$$" type veth peer name "cb${i}x$$"
    ip link set "cn${i}x$$" netns "$ns"
    ip link set "cb${i}x$$" netns "$br"
    ip -n "$ns" link set "cn${i}x$$" name eth0
    ip -n "$br" link set "cb${i}x$$" name "p$i"
    ip -n "$br" link set "p$i" master br0
    ip -n "$br" link set "p$i" up
    ip -n "$ns" addr add "$(addr "$prefix" "$i")/24" dev eth0
    ip -n "$ns" link set eth0 up
  done
  trap - ERR
}

case "${1:-}" in
  up) up "$2" "$3" ;;
  down) down "$2" ;;
  addr) addr "$2" "$3" ;;
  *) echo "usage: $0 up PREFIX N | down PREFIX | addr PREFIX I" >&2; exit 2 ;;
esac

processes:
  - name: stable
    components:
      - component: listener
  - name: flaky
    respawn: true
    respawn_delay_s: 0.2
    components:
      - component: talker

# Demo launch: a talker in its own process, a listener composed with a second talker.
# Format: see README.md ("Launch files").
environment:
  ROS_LOCALHOST_ONLY: "1"
processes:
  - name: talker_process
    components:
      - component: talker
        params: ../config/demo.yaml
  - name: listener_process
    respawn: true
    components:
      - component: listener
        params: ../config/demo.yaml
      - component: talker
        name: second_talker
        parameters: {rate_hz: "1", text: second}

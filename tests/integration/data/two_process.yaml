# Two processes: a talker alone, and a listener composed with a second talker.
processes:
  - name: talker_process
    components:
      - component: talker
        parameters: {rate_hz: "20"}
  - name: listener_process
    components:
      - component: listener
      - component: talker
        name: composed_talker
        parameters: {topic: /composed, rate_hz: "20"}

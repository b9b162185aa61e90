processes:
  - name: talker_process
    components:
      - component: talker
        params: bad_rate.yaml

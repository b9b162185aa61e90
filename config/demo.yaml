# Parameters of the demo talker/listener (ROS 2 parameter YAML).
talker:
  ros__parameters:
    rate_hz: 10.0
    text: "hello from endoscan"
listener:
  ros__parameters:
    topic: /chatter

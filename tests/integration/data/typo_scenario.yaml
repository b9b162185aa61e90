sim:
  ros__parameters:
    tissue:
      textur: fibrous

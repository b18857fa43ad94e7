# A sharded harness run as a Kubernetes Indexed Job: each pod gets JOB_COMPLETION_INDEX,
# renders its share of the suite (balanced by pixels x samples) into the shared volume as
# shards/part-I-of-N.json, and a failed index is retried on its own (backoffLimitPerIndex;
# Kubernetes 1.29+). Exit codes: 0 pass, 1 a picture failed, 2 bad input, 3 device failure;
# the podFailurePolicy retries only 3 and fails the index on 1 or 2 at once.
# When every index is done: ashlar merge /out  (e.g. a second Job, or by hand).
apiVersion: batch/v1
kind: Job
metadata:
  name: ashlar-harness
spec:
  completionMode: Indexed
  completions: 4          # the shard count; keep --shards equal to it
  parallelism: 4
  backoffLimitPerIndex: 2
  maxFailedIndexes: 4
  podFailurePolicy:
    rules:
      - action: FailIndex
        onExitCodes:
          containerName: ashlar
          operator: In
          values: [1, 2]
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: ashlar
          image: ashlar:lavapipe      # or ashlar:nvidia with the NVIDIA runtime class
          args: ["harness", "/work/tests/suite.toml", "--out", "/out", "--shards", "4"]
          # Frames instead (a 240-frame turntable, 60 frames an index):
          # args: ["render", "/work/scenes/showcase.toml", "--frames", "240",
          #        "-o", "/out/frames/f-###.png", "--shards", "4"]
          # A GPU shared with other work: add "--memory-limit", "8G" (out of it: exit 3).
          resources:
            requests: { cpu: "2", memory: 2Gi }
          volumeMounts:
            - { name: out, mountPath: /out }
      volumes:
        - name: out
          persistentVolumeClaim:
            claimName: ashlar-out     # ReadWriteMany: every pod writes its own files into it

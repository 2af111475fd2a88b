# A Lagoon job as a Kubernetes Indexed Job: pod i runs shard i of N
# (JOB_COMPLETION_INDEX -> --shard i/N; N = spec.completions, repeated in the command),
# writing to /shards/shard-i on a ReadWriteMany volume every pod mounts. Image: built from
# deploy/Dockerfile (`docker build -f deploy/Dockerfile -t lagoon .`). When the Job is
# complete, join the shards in any pod mounting the volume:
#   lagoon merge dataset /shards/shard-* --out /shards/merged
# A pod that fails is retried up to backoffLimitPerIndex times (Kubernetes >= 1.29);
# dataset and campaign shards resume from what the failed pod wrote.
apiVersion: batch/v1
kind: Job
metadata:
  name: lagoon-dataset
spec:
  completionMode: Indexed
  completions: 8
  parallelism: 8
  backoffLimitPerIndex: 3
  maxFailedIndexes: 0
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: lagoon
          image: lagoon:latest
          command: ["/bin/sh", "-c"]
          args:
            - >-
              exec /opt/lagoon/deploy/run-shard.sh dataset "$JOB_COMPLETION_INDEX" 8 /shards --
              --frames 1000000 --seed 7 --renderers 1
          resources:
            requests: {cpu: "1", memory: 2Gi}
            limits: {memory: 4Gi}
            # A renderer on a GPU instead of lavapipe (NVIDIA device plugin):
            # limits: {nvidia.com/gpu: 1, memory: 4Gi}
          volumeMounts:
            - {name: shards, mountPath: /shards}
      volumes:
        - name: shards
          persistentVolumeClaim:
            claimName: lagoon-shards

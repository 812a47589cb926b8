# A furrow dataset as a Kubernetes Indexed Job: pod I of N renders shard I/N into one shared volume;
# the pod that finishes last writes manifest.json (docs/cluster.md). Keep `completions` and the N in
# --shard equal. A retried pod resumes its shard (finished samples are skipped, partial ones redone).
#
#   kubectl apply -f scripts/cluster/furrow-dataset-job.yaml
apiVersion: batch/v1
kind: Job
metadata:
  name: furrow-dataset
spec:
  completionMode: Indexed
  completions: 100          # N shards
  parallelism: 20           # pods at once
  backoffLimitPerIndex: 3   # Kubernetes 1.29+; older clusters: backoffLimit
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: furrow
          image: registry.example.org/furrow:latest   # an image with furrow on PATH and the model data
          command: ["/bin/sh", "-c"]
          args:
            - >-
              exec furrow dataset --config /config/dataset.json --out /data/furrow-100k
              --shard "${JOB_COMPLETION_INDEX}/100" --jobs 1
          resources:
            requests: {cpu: "8", memory: 8Gi}
            limits: {cpu: "8", memory: 8Gi}
          volumeMounts:
            - {name: config, mountPath: /config, readOnly: true}
            - {name: data, mountPath: /data}
      volumes:
        - name: config
          configMap: {name: furrow-dataset-config}      # kubectl create configmap furrow-dataset-config --from-file=dataset.json
        - name: data
          persistentVolumeClaim: {claimName: furrow-data}   # ReadWriteMany (NFS, CephFS, ...): every pod writes into it

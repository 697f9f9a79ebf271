export default function Learn() {
  return <main className="page"><h1>Learn from transcripts</h1></main>;
}

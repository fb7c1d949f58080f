#include "io/vtk_writer.hpp"

#include <cmath>
#include <cstdint>
#include <cstring>
#include <sstream>

#include "io/output_files.hpp"

namespace millsim {

namespace {

// Collects data arrays and writes them after the XML header as raw appended data.
class AppendedData {
 public:
  template <typename T>
  std::string add(const std::string& name, const char* type, int components,
                  const std::vector<T>& values) {
    std::ostringstream os;
    os << "<DataArray type=\"" << type << "\" Name=\"" << name << "\" NumberOfComponents=\""
       << components << "\" format=\"appended\" offset=\"" << blob_.size() << "\"/>\n";
    const std::uint64_t bytes = values.size() * sizeof(T);
    append(&bytes, sizeof bytes);
    append(values.data(), bytes);
    return os.str();
  }
  const std::string& blob() const { return blob_; }

 private:
  void append(const void* data, std::size_t n) { blob_.append(static_cast<const char*>(data), n); }
  std::string blob_;
};

template <typename Array>  // std::vector<Vec3> or Vec3Array
std::vector<double> flatten(const Array& v) {
  std::vector<double> out;
  out.reserve(3 * v.size());
  for (const Vec3& x : v) {
    out.push_back(x.x);
    out.push_back(x.y);
    out.push_back(x.z);
  }
  return out;
}

std::string polydata(std::size_t points, std::size_t verts, std::size_t polys,
                     const std::string& point_data, const std::string& points_xml,
                     const std::string& cells_xml, const AppendedData& data,
                     const std::string& cell_data = "") {
  std::ostringstream os;
  os << "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"1.0\" "
        "byte_order=\"LittleEndian\" header_type=\"UInt64\">\n<PolyData>\n<Piece "
        "NumberOfPoints=\""
     << points << "\" NumberOfVerts=\"" << verts << "\" NumberOfLines=\"0\" NumberOfStrips=\"0\" "
     << "NumberOfPolys=\"" << polys << "\">\n<PointData>\n"
     << point_data << "</PointData>\n"
     << (cell_data.empty() ? "" : "<CellData>\n" + cell_data + "</CellData>\n") << "<Points>\n"
     << points_xml << "</Points>\n"
     << cells_xml << "</Piece>\n</PolyData>\n<AppendedData encoding=\"raw\">\n_" << data.blob()
     << "\n</AppendedData>\n</VTKFile>\n";
  return os.str();
}

}  // namespace

void write_image_vti(const std::string& path, const std::array<int, 3>& cells, const Vec3& origin,
                     double spacing, const std::vector<ImageArray>& arrays) {
  AppendedData data;
  std::string cell_data;
  for (const ImageArray& a : arrays)
    cell_data += data.add(a.name, "Float64", a.components, *a.values);
  std::ostringstream os;
  os.precision(17);
  os << "<?xml version=\"1.0\"?>\n<VTKFile type=\"ImageData\" version=\"1.0\" "
        "byte_order=\"LittleEndian\" header_type=\"UInt64\">\n<ImageData WholeExtent=\"0 "
     << cells[0] << " 0 " << cells[1] << " 0 " << cells[2] << "\" Origin=\"" << origin.x << ' '
     << origin.y << ' ' << origin.z << "\" Spacing=\"" << spacing << ' ' << spacing << ' '
     << spacing << "\">\n<Piece Extent=\"0 " << cells[0] << " 0 " << cells[1] << " 0 " << cells[2]
     << "\">\n<CellData>\n"
     << cell_data << "</CellData>\n</Piece>\n</ImageData>\n<AppendedData encoding=\"raw\">\n_"
     << data.blob() << "\n</AppendedData>\n</VTKFile>\n";
  write_text_atomic(path, os.str());
}

void write_turned_grid_vts(const std::string& path, const std::array<int, 3>& cells,
                           const Vec3& origin, double spacing, double angle,
                           const std::vector<ImageArray>& arrays) {
  AppendedData data;
  std::string cell_data;
  for (const ImageArray& a : arrays)
    cell_data += data.add(a.name, "Float64", a.components, *a.values);
  const double c = std::cos(angle), s = std::sin(angle);
  std::vector<double> points;
  points.reserve(3 * static_cast<std::size_t>(cells[0] + 1) * (cells[1] + 1) * (cells[2] + 1));
  for (int k = 0; k <= cells[2]; ++k)
    for (int j = 0; j <= cells[1]; ++j)
      for (int i = 0; i <= cells[0]; ++i) {
        const double x = origin.x + i * spacing, y = origin.y + j * spacing;
        points.push_back(c * x - s * y);
        points.push_back(s * x + c * y);
        points.push_back(origin.z + k * spacing);
      }
  const std::string points_xml = data.add("Points", "Float64", 3, points);
  std::ostringstream os;
  const std::string extent = "0 " + std::to_string(cells[0]) + " 0 " + std::to_string(cells[1]) +
                             " 0 " + std::to_string(cells[2]);
  os << "<?xml version=\"1.0\"?>\n<VTKFile type=\"StructuredGrid\" version=\"1.0\" "
        "byte_order=\"LittleEndian\" header_type=\"UInt64\">\n<StructuredGrid WholeExtent=\""
     << extent << "\">\n<Piece Extent=\"" << extent << "\">\n<CellData>\n"
     << cell_data << "</CellData>\n<Points>\n"
     << points_xml << "</Points>\n</Piece>\n</StructuredGrid>\n<AppendedData encoding=\"raw\">\n_"
     << data.blob() << "\n</AppendedData>\n</VTKFile>\n";
  write_text_atomic(path, os.str());
}

void write_particles_vtp(const std::string& path, const Particles& p) {
  AppendedData data;
  std::string point_data;
  point_data += data.add("radius", "Float64", 1, p.radius);
  point_data += data.add("velocity", "Float64", 3, flatten(p.velocity));
  point_data += data.add("angular_velocity", "Float64", 3, flatten(p.angular_velocity));
  point_data += data.add("id", "Int64", 1, p.id);
  const std::string points = data.add("Points", "Float64", 3, flatten(p.position));
  std::vector<std::int64_t> connectivity(p.size()), offsets(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) {
    connectivity[i] = static_cast<std::int64_t>(i);
    offsets[i] = static_cast<std::int64_t>(i + 1);
  }
  std::string cells = "<Verts>\n";
  cells += data.add("connectivity", "Int64", 1, connectivity);
  cells += data.add("offsets", "Int64", 1, offsets);
  cells += "</Verts>\n";
  write_text_atomic(path, polydata(p.size(), p.size(), 0, point_data, points, cells, data));
}

void write_surface_vtp(const std::string& path, const SurfaceMesh& mesh,
                       const std::vector<ImageArray>& cell_arrays) {
  AppendedData data;
  std::string cell_data;
  for (const ImageArray& a : cell_arrays)
    cell_data += data.add(a.name, "Float64", a.components, *a.values);
  const std::string points = data.add("Points", "Float64", 3, flatten(mesh.points));
  std::vector<std::int64_t> connectivity, offsets;
  for (const auto& t : mesh.triangles) {
    for (int v : t) connectivity.push_back(v);
    offsets.push_back(static_cast<std::int64_t>(connectivity.size()));
  }
  std::string cells = "<Polys>\n";
  cells += data.add("connectivity", "Int64", 1, connectivity);
  cells += data.add("offsets", "Int64", 1, offsets);
  cells += "</Polys>\n";
  write_text_atomic(path, polydata(mesh.points.size(), 0, mesh.triangles.size(), "", points, cells,
                                   data, cell_data));
}

void write_pvd(const std::string& path,
               const std::vector<std::pair<double, std::string>>& entries) {
  std::ostringstream os;
  os << "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\">\n<Collection>\n";
  for (const auto& [time, file] : entries)
    os << "<DataSet timestep=\"" << time << "\" part=\"0\" file=\"" << file << "\"/>\n";
  os << "</Collection>\n</VTKFile>\n";
  write_text_atomic(path, os.str());
}

}  // namespace millsim
